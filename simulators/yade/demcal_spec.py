"""A demcal spec for the YADE scripts: the TOML file, `section.key=value` overrides (values read as
TOML), and get(section, name, default) that stops naming the file and key when a required key is
missing."""
import tomllib


def load(spec_path, overrides):
    with open(spec_path, 'rb') as f:
        spec = tomllib.load(f)
    for item in overrides:
        key, value = item.split('=', 1)
        section, name = key.split('.', 1)
        spec.setdefault(section, {})[name] = tomllib.loads('v = ' + value)['v']

    def get(section, name, default=None):
        value = spec.get(section, {}).get(name, default)
        if value is None:
            raise SystemExit(f'{spec_path}: missing {section}.{name}')
        return value

    return spec, get
