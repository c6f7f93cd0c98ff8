// libflapkit_mat.so: the MAT-file reader and writer of sysid/mat_file.h, through matio (Debian
// libmatio-dev, built with HDF5, so that v7.3 files are read as well as v4/v5/v7). A module of its
// own, loaded on first use (internal/module_loader.h), so that the program does not load matio,
// HDF5 and curl for commands that read and write no MAT file (issue 15, item 8).
#include "internal/mat_module.h"

#include <matio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

#include "sysid/error.h"

namespace sysid::internal {
namespace {

// matio reports its errors through a log function that prints to stderr; the contract allows one
// error line, written by the program, so matio's messages are dropped (every failure is detected
// from the return values and reported by the InputError below).
void SilentLog(int /*level*/, char* /*message*/) {}

void SilenceMatio() {
  static const bool silenced = [] {
    Mat_LogInitFunc("flapkit", &SilentLog);
    return true;
  }();
  (void)silenced;
}

struct MatCloser {
  void operator()(mat_t* m) const {
    if (m) Mat_Close(m);
  }
};
struct VarFreer {
  void operator()(matvar_t* v) const {
    if (v) Mat_VarFree(v);
  }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

const char* ClassName(matio_classes c) {
  switch (c) {
    case MAT_C_CELL:
      return "a cell array";
    case MAT_C_STRUCT:
      return "a struct";
    case MAT_C_OBJECT:
      return "an object";
    case MAT_C_CHAR:
      return "a char array";
    case MAT_C_SPARSE:
      return "a sparse matrix";
    case MAT_C_FUNCTION:
      return "a function handle";
    case MAT_C_OPAQUE:
      return "an opaque object";
    default:
      return "not numeric";
  }
}

std::string Variables(mat_t* mat) {
  Mat_Rewind(mat);
  std::string names;
  int count = 0;
  while (matvar_t* v = Mat_VarReadNextInfo(mat)) {
    if (v->name && count < 12) names += std::string(count ? ", " : "") + v->name;
    ++count;
    Mat_VarFree(v);
  }
  if (count == 0) return "it has no variables";
  return "it has " + names + (count > 12 ? ", ..." : "");
}

// matio reads a v5 variable whose data the file cut short without an error (the rest of the
// array is then undefined), so a v5 file's top-level elements are checked against the file's
// length first: each is an 8-byte tag (type, byte count) and its data, miMATRIX padded to 8 bytes.
void CheckV5Complete(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return;  // Mat_Open read it; a failure here shows later
  unsigned char header[128];
  const bool ok = std::fread(header, 1, sizeof header, f) == sizeof header;
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  const bool swap = header[126] == 'M' && header[127] == 'I';  // written big-endian
  long offset = 128;
  bool truncated = !ok;
  while (!truncated && offset < size) {
    unsigned char tag[8];
    std::fseek(f, offset, SEEK_SET);
    if (std::fread(tag, 1, sizeof tag, f) != sizeof tag) {
      truncated = true;
      break;
    }
    auto word = [&](int at) {
      const unsigned char* b = tag + at;
      return swap ? (uint32_t{b[0]} << 24 | uint32_t{b[1]} << 16 | uint32_t{b[2]} << 8 | b[3])
                  : (uint32_t{b[3]} << 24 | uint32_t{b[2]} << 16 | uint32_t{b[1]} << 8 | b[0]);
    };
    const uint32_t type = word(0);
    long bytes = static_cast<long>(word(4));
    if (type == 14) bytes = (bytes + 7) / 8 * 8;  // miMATRIX: padded to 8 bytes
    if (offset + 8 + bytes > size) truncated = true;
    offset += 8 + bytes;
  }
  std::fclose(f);
  if (truncated) {
    throw InputError(path, 0, 0,
                     "the file is truncated (its last variable ends " +
                         std::to_string(offset - size) +
                         " bytes after the end of the file; write it again)");
  }
}

bool HasVariable(mat_t* mat, const std::string& name) {
  VarPtr v(Mat_VarReadInfo(mat, name.c_str()));
  return v != nullptr;
}

// A real numeric (double or single) vector; `field` names the MatOptions field that names it.
Eigen::VectorXd ReadVector(mat_t* mat, const std::string& path, const std::string& name,
                           const std::string& field) {
  VarPtr info(Mat_VarReadInfo(mat, name.c_str()));
  if (!info) {
    throw InputError(
        path, 0, 0,
        "no variable '" + name + "' (" + Variables(mat) + "; choose one with " + field + ")");
  }
  const matio_classes c = info->class_type;
  if (c != MAT_C_DOUBLE && c != MAT_C_SINGLE) {
    std::string cls = ClassName(c);
    if (c == MAT_C_INT8 || c == MAT_C_UINT8 || c == MAT_C_INT16 || c == MAT_C_UINT16 ||
        c == MAT_C_INT32 || c == MAT_C_UINT32 || c == MAT_C_INT64 || c == MAT_C_UINT64) {
      cls = "an integer array";
    }
    throw InputError(path, 0, 0,
                     "variable '" + name + "' is " + cls +
                         " (give a real double or single vector, e.g. double(" + name + "))");
  }
  if (info->isComplex) {
    throw InputError(
        path, 0, 0,
        "variable '" + name + "' is complex (give real samples, e.g. real(" + name + "))");
  }
  if (info->isLogical) {
    throw InputError(path, 0, 0, "variable '" + name + "' is logical (give real samples)");
  }
  size_t elements = 1;
  int non_singleton = 0;
  std::string shape;
  for (int k = 0; k < info->rank; ++k) {
    elements *= info->dims[k];
    if (info->dims[k] != 1) ++non_singleton;
    shape += (k ? " x " : "") + std::to_string(info->dims[k]);
  }
  if (elements == 0)
    throw InputError(path, 0, 0, "variable '" + name + "' is empty (" + shape + ")");
  if (non_singleton > 1) {
    throw InputError(path, 0, 0,
                     "variable '" + name + "' is " + shape +
                         " (give a vector: one row or one column of samples)");
  }
  VarPtr v(Mat_VarRead(mat, name.c_str()));
  if (!v || !v->data ||
      v->nbytes < elements * (c == MAT_C_DOUBLE ? sizeof(double) : sizeof(float))) {
    throw InputError(
        path, 0, 0,
        "cannot read variable '" + name + "': the file is truncated or damaged (write it again)");
  }
  Eigen::VectorXd out(static_cast<Eigen::Index>(elements));
  if (v->data_type == MAT_T_DOUBLE) {
    const double* p = static_cast<const double*>(v->data);
    for (size_t i = 0; i < elements; ++i) out(static_cast<Eigen::Index>(i)) = p[i];
  } else if (v->data_type == MAT_T_SINGLE) {
    const float* p = static_cast<const float*>(v->data);
    for (size_t i = 0; i < elements; ++i) out(static_cast<Eigen::Index>(i)) = p[i];
  } else {
    throw InputError(
        path, 0, 0,
        "variable '" + name + "' has an unexpected data type " + "(write it again as double)");
  }
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out(i))) {
      throw InputError(path, 0, 0,
                       "variable '" + name + "', sample " + std::to_string(i + 1) +
                           " is not finite (remove or replace NaN and Inf samples)");
    }
  }
  return out;
}

// Variables to write; they own their data (matio copies it).
VarPtr Matrix(const char* name, const double* data, size_t rows, size_t cols) {
  size_t dims[2] = {rows, cols};
  VarPtr v(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(data), 0));
  if (!v) throw std::runtime_error(std::string("cannot create MAT variable ") + (name ? name : ""));
  return v;
}

VarPtr Text(const std::string& s) {
  size_t dims[2] = {1, s.size()};
  VarPtr v(Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(s.data()), 0));
  if (!v) throw std::runtime_error("cannot create a MAT char array");
  return v;
}

// A MATLAB field name: letters, digits and _, starting with a letter, at most 63 characters.
std::string FieldName(const std::string& key) {
  std::string s;
  for (char ch : key) s += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) s = "f_" + s;
  return s.substr(0, 63);
}

VarPtr Provenance(const nlohmann::json& provenance) {
  std::vector<std::string> names;
  std::vector<VarPtr> values;
  if (provenance.is_object()) {
    for (auto it = provenance.begin(); it != provenance.end(); ++it) {
      std::string name = FieldName(it.key());
      if (std::find(names.begin(), names.end(), name) != names.end()) continue;
      const nlohmann::json& x = it.value();
      if (x.is_number()) {
        const double d = x.get<double>();
        values.push_back(Matrix(nullptr, &d, 1, 1));
      } else if (x.is_boolean()) {
        const double d = x.get<bool>() ? 1.0 : 0.0;
        values.push_back(Matrix(nullptr, &d, 1, 1));
      } else if (x.is_string()) {
        values.push_back(Text(x.get<std::string>()));
      } else {
        values.push_back(Text(x.dump()));
      }
      names.push_back(name);
    }
  }
  std::vector<const char*> fields;
  for (const std::string& n : names) fields.push_back(n.c_str());
  size_t dims[2] = {1, 1};
  VarPtr s(Mat_VarCreateStruct("provenance", 2, dims, fields.empty() ? nullptr : fields.data(),
                               static_cast<unsigned>(fields.size())));
  if (!s) throw std::runtime_error("cannot create the MAT struct provenance");
  for (size_t k = 0; k < names.size(); ++k) {
    // The struct owns the field from here on (Mat_VarFree frees it with the struct).
    Mat_VarSetStructFieldByName(s.get(), fields[k], 0, values[k].release());
  }
  return s;
}

IoRecord ReadIo(const std::string& path, const MatOptions& options) {
  SilenceMatio();
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InputError(
        path, 0, 0, std::string("cannot read file: ") + std::strerror(errno) + " (check the path)");
  }
  if (S_ISDIR(st.st_mode))
    throw InputError(path, 0, 0, "is a folder, not a file (give the file's path)");
  if (::access(path.c_str(), R_OK) != 0) {
    throw InputError(
        path, 0, 0, std::string("cannot read file: ") + std::strerror(errno) + " (check the path)");
  }
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) {
    throw InputError(path, 0, 0,
                     "not a MAT file that can be read (MATLAB v4, v5, v7 or v7.3; "
                     "save it with save(FILE, 'u', 'y') in MATLAB or Octave)");
  }
  if (Mat_GetVersion(mat.get()) == MAT_FT_MAT5) CheckV5Complete(path);
  IoRecord rec;
  rec.source = path;
  rec.u = ReadVector(mat.get(), path, options.input_var, "'input_var'");
  rec.y = ReadVector(mat.get(), path, options.output_var, "'output_var'");
  rec.header = {options.input_var, options.output_var};
  if (rec.u.size() != rec.y.size()) {
    throw InputError(path, 0, 0,
                     "'" + options.input_var + "' has " + std::to_string(rec.u.size()) +
                         " samples, '" + options.output_var + "' " + std::to_string(rec.y.size()) +
                         " (give vectors of one length)");
  }
  std::string time_var = options.time_var;
  if (options.fs_hz > 0) {
    rec.sample_rate_hz = options.fs_hz;
    return rec;
  }
  if (time_var.empty()) {
    if (HasVariable(mat.get(), "t"))
      time_var = "t";
    else if (HasVariable(mat.get(), "time"))
      time_var = "time";
    else {
      throw InputError(path, 0, 0,
                       "no sample rate: give 'fs_hz' HZ, or 'time_var' NAME for a time "
                       "vector (" +
                           Variables(mat.get()) + ")");
    }
  }
  const Eigen::VectorXd t = ReadVector(mat.get(), path, time_var, "'time_var'");
  if (t.size() != rec.u.size()) {
    throw InputError(path, 0, 0,
                     "time vector '" + time_var + "' has " + std::to_string(t.size()) +
                         " samples, '" + options.input_var + "' " + std::to_string(rec.u.size()) +
                         " (give vectors of one length)");
  }
  if (t.size() < 2)
    throw InputError(path, 0, 0, "time vector '" + time_var + "' has one sample: give 'fs_hz'");
  // As for CSV records (csv.cc): each step is compared with the median step (one dropped
  // sample is reported where it is), the rate is 1 / the mean step.
  const double dt = (t(t.size() - 1) - t(0)) / static_cast<double>(t.size() - 1);
  std::vector<double> steps(static_cast<size_t>(t.size() - 1));
  for (Eigen::Index k = 1; k < t.size(); ++k) steps[static_cast<size_t>(k - 1)] = t(k) - t(k - 1);
  std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2), steps.end());
  const double reference = steps[steps.size() / 2];
  for (Eigen::Index k = 1; k < t.size(); ++k) {
    const double step = t(k) - t(k - 1);
    if (!(step > 0)) {
      throw InputError(path, 0, 0,
                       "time vector '" + time_var + "' does not increase at sample " +
                           std::to_string(k + 1) + " (it must increase strictly; or give 'fs_hz')");
    }
    if (!(std::abs(step - reference) <= options.time_tolerance * reference)) {
      throw InputError(path, 0, 0,
                       "time vector '" + time_var + "' is not uniform at sample " +
                           std::to_string(k + 1) + " (step " + std::to_string(step) +
                           " s, median step " + std::to_string(reference) +
                           " s; resample, or give 'fs_hz')");
    }
  }
  if (!(dt > 0) || !std::isfinite(1.0 / dt)) {
    throw InputError(path, 0, 0,
                     "time vector '" + time_var + "' gives no sample rate (give 'fs_hz')");
  }
  rec.sample_rate_hz = 1.0 / dt;
  return rec;
}

void WriteMat(const StateSpace& sys, const std::string& path) {
  SilenceMatio();
  std::vector<char> tmpl(path.begin(), path.end());
  const char suffix[] = ".tmp.XXXXXX";
  tmpl.insert(tmpl.end(), suffix, suffix + sizeof(suffix));  // includes the NUL
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  ::close(fd);
  const std::string tmp(tmpl.data());
  auto fail = [&](const std::string& why) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + why);
  };
  {
    MatPtr mat(Mat_CreateVer(tmp.c_str(), "MATLAB 5.0 MAT-file, written by flapkit", MAT_FT_MAT5));
    if (!mat) fail("matio could not create the file");
    const Eigen::MatrixXd A = sys.A;
    const Eigen::MatrixXd B = sys.B;
    const Eigen::MatrixXd C = sys.C;
    const double D = sys.D, Ts = sys.sample_time();
    std::vector<VarPtr> vars;
    vars.push_back(
        Matrix("A", A.data(), static_cast<size_t>(A.rows()), static_cast<size_t>(A.cols())));
    vars.push_back(Matrix("B", B.data(), static_cast<size_t>(B.rows()), 1));
    vars.push_back(Matrix("C", C.data(), 1, static_cast<size_t>(C.cols())));
    vars.push_back(Matrix("D", &D, 1, 1));
    vars.push_back(Matrix("Ts", &Ts, 1, 1));
    vars.push_back(Provenance(sys.provenance));
    for (const VarPtr& v : vars) {
      if (Mat_VarWrite(mat.get(), v.get(), MAT_COMPRESSION_NONE) != 0) {
        fail(std::string("matio could not write variable ") + v->name);
      }
    }
  }
  mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(tmp.c_str(), 0666 & ~mask);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail(std::strerror(errno));
}

// Every exception of the work above is turned into a MatStatus here: none crosses into the
// program, which throws its own (sysid/mat_file.cc).
template <typename F>
void Guard(MatStatus* status, F&& work) {
  try {
    work();
    status->kind = MatStatus::kNone;
  } catch (const InputError& e) {
    status->kind = MatStatus::kInput;
    status->file = e.file();
    status->line = e.line();
    status->column = e.column();
    const std::string prefix = InputError::Format(e.file(), e.line(), e.column(), "");
    const std::string what = e.what();
    status->message =
        what.compare(0, prefix.size(), prefix) == 0 ? what.substr(prefix.size()) : what;
  } catch (const std::bad_alloc&) {
    status->kind = MatStatus::kNoMemory;
  } catch (const std::exception& e) {
    status->kind = MatStatus::kRuntime;
    status->message = e.what();
  }
}

void ReadIoEntry(const std::string& path, const MatOptions& options, IoRecord* record,
                 MatStatus* status) {
  Guard(status, [&] { *record = ReadIo(path, options); });
}

void WriteStateSpaceEntry(const StateSpace& sys, const std::string& path, MatStatus* status) {
  Guard(status, [&] { WriteMat(sys, path); });
}

const MatModule kModule = {kMatModuleAbi, &ReadIoEntry, &WriteStateSpaceEntry};

}  // namespace
}  // namespace sysid::internal

extern "C" __attribute__((visibility("default"))) const sysid::internal::MatModule*
flapkit_mat_module_v1() {
  return &sysid::internal::kModule;
}
