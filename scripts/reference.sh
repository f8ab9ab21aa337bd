#!/usr/bin/env bash
# The command reference, made from the binary's own lists: `demcal keys` (every spec key),
# `demcal fields` (every run output) and each command's --help, into docs/reference/.
# Usage: scripts/reference.sh DEMCAL SOURCE_DIR [--check]
#   writes docs/reference/{keys.txt,fields.txt,commands.md} under SOURCE_DIR; with --check writes
#   nothing and exits 1 naming the file that differs from what the binary prints (ctest `reference`).
# Paths under SOURCE_DIR print as <source>, so that the reference does not depend on the checkout.
set -euo pipefail
demcal="$1"; src="$(cd "$2" && pwd)"; check="${3:-}"
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
strip() { sed -e "s|$demcal|demcal|g" -e "s|$src|<source>|g"; }
"$demcal" keys | strip > "$out/keys.txt"
"$demcal" fields | strip > "$out/fields.txt"
{
  echo "# demcal commands"
  echo
  echo "Each command's \`--help\`, as the binary prints it (made by \`scripts/reference.sh\`; the ctest"
  echo "\`reference\` fails when this file and the binary differ). Spec keys: [keys.txt](keys.txt); run"
  echo "outputs: [fields.txt](fields.txt)."
  echo
  echo '```'
  "$demcal" --help | strip
  echo '```'
  for c in $("$demcal" --help | awk '/^Subcommands:/ { on = 1; next } on && NF { print $1 }'); do
    echo
    echo "## demcal $c"
    echo
    echo '```'
    "$demcal" "$c" --help | strip
    echo '```'
  done
} > "$out/commands.md"
for f in keys.txt fields.txt commands.md; do
  if [ "$check" = --check ]; then
    if ! cmp -s "$out/$f" "$src/docs/reference/$f"; then
      echo "docs/reference/$f differs from what the binary prints (run scripts/reference.sh build/demcal . to remake it):"
      diff "$src/docs/reference/$f" "$out/$f" | head -20 || true
      exit 1
    fi
  else
    cp "$out/$f" "$src/docs/reference/$f"
  fi
done
[ "$check" = --check ] && echo "reference: up to date" || echo "reference: written to $src/docs/reference"
