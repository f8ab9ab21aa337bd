#include "run_h5.hpp"

#include "temporary_path.hpp"

#include <hdf5.h>

#include <cstdio>
#include <stdexcept>

namespace demcal {

namespace {

void check(herr_t status, const std::string& path, const char* what) {
  if (status < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
}
hid_t check_id(hid_t id, const std::string& path, const char* what) {
  if (id < 0) throw std::runtime_error(path + ": HDF5 error while " + what);
  return id;
}

void write_string_attr(hid_t loc, const char* name, const std::string& value, const std::string& path) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.empty() ? 1 : value.size());
  H5Tset_cset(type, H5T_CSET_UTF8);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr = check_id(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), path, "creating an attribute");
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  check(H5Awrite(attr, type, padded.data()), path, "writing an attribute");
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

std::string read_string_attr(hid_t loc, const char* name, const std::string& path) {
  hid_t attr = check_id(H5Aopen(loc, name, H5P_DEFAULT), path, "opening an attribute");
  hid_t type = H5Aget_type(attr);
  size_t size = H5Tget_size(type);
  std::string value(size, '\0');
  check(H5Aread(attr, type, value.data()), path, "reading an attribute");
  H5Tclose(type);
  H5Aclose(attr);
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

}  // namespace

namespace {
using Columns = std::vector<std::pair<std::string, std::vector<double>>>;

// A group of named columns (/fabric, /shear_box); not written when empty.
void write_column_group(hid_t file, const char* name, const Columns& columns, const std::string& path) {
  if (columns.empty()) return;
  hid_t group = check_id(H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path, "creating a column group");
  for (const auto& [column, values] : columns) {
    const hsize_t m = values.size();
    hid_t s = H5Screate_simple(1, &m, nullptr);
    hid_t ds = check_id(H5Dcreate2(group, column.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path,
                        "creating a column dataset");
    if (m) check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), path, "writing a column");
    H5Dclose(ds);
    H5Sclose(s);
  }
  H5Gclose(group);
}

// The columns of a group in name order; none when the group is absent.
Columns read_column_group(hid_t file, const char* name, const std::string& path) {
  Columns out;
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) return out;
  hid_t group = check_id(H5Gopen2(file, name, H5P_DEFAULT), path, "opening a column group");
  std::vector<std::string> names;
  H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
             [](hid_t, const char* column, const H5L_info_t*, void* names_out) -> herr_t {
               static_cast<std::vector<std::string>*>(names_out)->push_back(column);
               return 0;
             },
             &names);
  for (const std::string& column : names) {
    hid_t ds = check_id(H5Dopen2(group, column.c_str(), H5P_DEFAULT), path, "opening a column dataset");
    hid_t space = H5Dget_space(ds);
    hsize_t m = 0;
    H5Sget_simple_extent_dims(space, &m, nullptr);
    std::vector<double> values(m);
    if (m) check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), path, "reading a column");
    out.emplace_back(column, std::move(values));
    H5Sclose(space);
    H5Dclose(ds);
  }
  H5Gclose(group);
  return out;
}

void write_scalars(hid_t file, const RunScalars& scalars, const std::string& path) {
  hid_t group = check_id(H5Gcreate2(file, "scalars", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path, "creating /scalars");
  hid_t space = H5Screate(H5S_SCALAR);
  for (const RunScalarField& f : kRunScalarFields) {
    hid_t attr = check_id(H5Acreate2(group, f.name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), path, "creating a scalar");
    check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &(scalars.*f.member)), path, "writing a scalar");
    H5Aclose(attr);
  }
  H5Sclose(space);
  write_string_attr(group, "fit_status", scalars.fit_status, path);
  H5Gclose(group);
}

// Files written before /scalars existed read back as NaN.
RunScalars read_scalars(hid_t file, const std::string& path) {
  RunScalars s;
  if (H5Lexists(file, "scalars", H5P_DEFAULT) <= 0) return s;
  hid_t group = check_id(H5Gopen2(file, "scalars", H5P_DEFAULT), path, "opening /scalars");
  for (const RunScalarField& f : kRunScalarFields) {
    if (H5Aexists(group, f.name) <= 0) continue;
    hid_t attr = check_id(H5Aopen(group, f.name, H5P_DEFAULT), path, "opening a scalar");
    check(H5Aread(attr, H5T_NATIVE_DOUBLE, &(s.*f.member)), path, "reading a scalar");
    H5Aclose(attr);
  }
  s.fit_status = read_string_attr(group, "fit_status", path);
  H5Gclose(group);
  return s;
}

void write_run_contents(hid_t file, const RunFile& run, const std::string& path) {
  write_string_attr(file, "spec_toml", run.spec_toml, path);
  write_string_attr(file, "status", run.outcome.text(), path);
  write_string_attr(file, "summary_json", run.summary_json, path);
  write_string_attr(file, "physics_id", run.physics_id, path);
  {
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = check_id(H5Acreate2(file, "seed", H5T_STD_U64LE, space, H5P_DEFAULT, H5P_DEFAULT), path, "creating the seed");
    check(H5Awrite(attr, H5T_NATIVE_UINT64, &run.seed), path, "writing the seed");
    H5Aclose(attr);
    H5Sclose(space);
  }
  hid_t group = check_id(H5Gcreate2(file, "curve", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path, "creating /curve");
  const hsize_t n = run.curve.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  std::vector<double> column(n);
  for (int c = 0; c < kCurveColumnCount; ++c) {
    for (size_t i = 0; i < n; ++i) column[i] = curve_value(run.curve[i], c);
    hid_t ds = check_id(H5Dcreate2(group, curve_column_name(c), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                        path, "creating a curve dataset");
    if (n) check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, column.data()), path, "writing the curve");
    H5Dclose(ds);
  }
  H5Sclose(space);
  H5Gclose(group);
  write_scalars(file, run.scalars, path);
  write_column_group(file, "fabric", run.fabric, path);
  write_column_group(file, "shear_box", run.shear_box, path);
}
}  // namespace

void write_run_h5(const std::string& path, const RunFile& run) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported through our exceptions
  const std::string tmp = unique_temporary_path(path);
  // Closing the file closes whatever an error left open, so a failed write leaks nothing.
  hid_t access = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fclose_degree(access, H5F_CLOSE_STRONG);
  hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
  H5Pclose(access);
  check_id(file, path, "creating the file");
  try {
    write_run_contents(file, run, path);
  } catch (...) {
    H5Fclose(file);
    std::remove(tmp.c_str());
    throw;
  }
  if (H5Fclose(file) < 0) {  // the data reach the disk here: a full disk fails now
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": HDF5 error while closing the file (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename " + tmp);
  }
}

RunFile read_run_h5(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t file = check_id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path, "opening the file");
  RunFile run;
  run.spec_toml = read_string_attr(file, "spec_toml", path);
  run.outcome = Outcome::parse(read_string_attr(file, "status", path));
  run.summary_json = read_string_attr(file, "summary_json", path);
  // Files written before physics ids carry the engine version in its place.
  run.physics_id = read_string_attr(file, H5Aexists(file, "physics_id") > 0 ? "physics_id" : "engine_version", path);
  hid_t attr = check_id(H5Aopen(file, "seed", H5P_DEFAULT), path, "opening the seed");
  check(H5Aread(attr, H5T_NATIVE_UINT64, &run.seed), path, "reading the seed");
  H5Aclose(attr);
  hid_t group = check_id(H5Gopen2(file, "curve", H5P_DEFAULT), path, "opening /curve");
  for (int c = 0; c < kCurveColumnCount; ++c) {
    // Files written before the broken_bond_fraction column lack it: their runs had no bonds.
    if (std::string(curve_column_name(c)) == "broken_bond_fraction" && H5Lexists(group, curve_column_name(c), H5P_DEFAULT) <= 0) continue;
    hid_t ds = check_id(H5Dopen2(group, curve_column_name(c), H5P_DEFAULT), path, "opening a curve dataset");
    hid_t space = H5Dget_space(ds);
    hsize_t n = 0;
    H5Sget_simple_extent_dims(space, &n, nullptr);
    if (c == 0) run.curve.resize(n);
    std::vector<double> column(n);
    if (n) check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, column.data()), path, "reading the curve");
    for (size_t i = 0; i < n && i < run.curve.size(); ++i) curve_value(run.curve[i], c) = column[i];
    H5Sclose(space);
    H5Dclose(ds);
  }
  H5Gclose(group);
  run.scalars = read_scalars(file, path);
  run.fabric = read_column_group(file, "fabric", path);
  run.shear_box = read_column_group(file, "shear_box", path);
  H5Fclose(file);
  return run;
}

}  // namespace demcal
