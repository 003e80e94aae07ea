#include "common/h5.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace gleb::h5 {

namespace {
void Check(herr_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error("HDF5: " + what);
}

/// A failed write to the file of `obj`: why, where the system can say (a full or read-only
/// filesystem, a quota), so that a full disk does not read as a bare "HDF5: flush".
void CheckWrite(herr_t r, const std::string& what, hid_t obj) {
  if (r >= 0) return;
  const int err = errno;  // what the driver's last write() set, if it was that
  std::string why;
  char name[4096] = {0};
  if (H5Fget_name(obj, name, sizeof name) > 0) {
    const std::filesystem::path dir = std::filesystem::path(name).parent_path();
    struct statvfs st {};
    if (statvfs(dir.empty() ? "." : dir.c_str(), &st) == 0) {
      const double free_b = static_cast<double>(st.f_bavail) * static_cast<double>(st.f_frsize);
      if (free_b < 1e6) {
        char b[256];
        std::snprintf(b, sizeof b,
                      ": no space left on the device (%.0f kB free on the filesystem of %s)",
                      free_b / 1e3, dir.empty() ? "." : dir.c_str());
        why = b;
      }
    }
    if (why.empty() &&
        (err == ENOSPC || err == EDQUOT || err == EFBIG || err == EROFS || err == EIO))
      why = std::string(": ") + std::strerror(err);
    why += std::string(" (writing ") + name + ")";
  }
  throw std::runtime_error("HDF5: " + what + why);
}
hid_t CheckId(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: " + what);
  return id;
}
// The reason, if another open file description holds a lock that stops this open (shared for
// a reader, exclusive for a writer); "" if none or the file is absent.
std::string Locked(const std::string& path, bool create) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return "";
  std::string why;
  if (::flock(fd, (create ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0 && errno == EWOULDBLOCK)
    why = create ? ": it is open in another process (a run, or a reader); close that first"
                 : ": it is open for writing (a run still writing it? logger_node keeps its output "
                   "file until the run ends); wait for the run to end, or read a copy";
  ::close(fd);  // (also releases the test lock)
  return why;
}
// Why HDF5 could not open or create `path` (it says only that it failed): the file's absence
// or permissions, or a lock held by another writer (HDF5 locks files with flock; logger_node
// holds its output until the run ends), or not an HDF5 file.
std::string Why(const std::string& path, bool create) {
  const int fd = ::open(path.c_str(), create ? O_RDWR : O_RDONLY);
  if (fd < 0) {
    if (create && errno == ENOENT) return "";  // (the directory's fault: HDF5 said enough)
    return std::string(": ") + std::strerror(errno);
  }
  ::close(fd);
  if (std::string why = Locked(path, create); !why.empty()) return why;
  if (!create && H5Fis_hdf5(path.c_str()) <= 0) return ": not an HDF5 file";
  return "";
}
}  // namespace

/// Once per process, before HDF5 is used: no error stack printed (we throw), and no clean-up
/// of HDF5 at exit: after a close that failed (a full disk) HDF5 1.10's own clean-up at exit
/// closes the file again and crashes (SIGSEGV in H5F__close_cb, seen here); every file is
/// closed by File before that.
static void Setup() {
  static const bool done = [] {
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

File File::Create(const std::string& path) {
  Setup();
  // H5Fcreate truncates before it tries the lock: a file open elsewhere (a reader, or another
  // run writing it) would be emptied and then refused. Refuse it untouched instead.
  if (const std::string why = Locked(path, true); !why.empty())
    throw std::runtime_error("HDF5: cannot create " + path + why);
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  return File(CheckId(id, id < 0 ? "cannot create " + path + Why(path, true) : ""));
}
File File::Open(const std::string& path) {
  Setup();
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  return File(CheckId(id, id < 0 ? "cannot open " + path + Why(path, false) : ""));
}
void File::Flush() {
  errno = 0;
  CheckWrite(H5Fflush(id_, H5F_SCOPE_GLOBAL), "flush", id_);
}
File::~File() {
  if (id_ >= 0) H5Fclose(id_);  // (errors: Close() reports them)
}
void File::Close() {
  if (id_ < 0) return;
  // The last data and metadata go out here: a full disk now must not pass for a whole file.
  errno = 0;
  const herr_t f = H5Fflush(id_, H5F_SCOPE_GLOBAL);
  const hid_t id = id_;
  if (f < 0) CheckWrite(f, "flush before close", id);  // throws; the destructor still closes
  id_ = -1;
  CheckWrite(H5Fclose(id), "close", id);
}

void MakeGroups(hid_t file, const std::string& path) {
  size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    const std::string p = path.substr(0, pos);
    if (p.empty() || p == "/") continue;
    if (H5Lexists(file, p.c_str(), H5P_DEFAULT) > 0) continue;
    hid_t g = CheckId(H5Gcreate2(file, p.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                      "create group " + p);
    H5Gclose(g);
  }
}

bool Exists(hid_t file, const std::string& path) {
  size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    const std::string p = path.substr(0, pos);
    if (p.empty() || p == "/") continue;
    if (H5Lexists(file, p.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

void WriteAttr(hid_t file, const std::string& object, const std::string& name,
               const std::string& value) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, value.empty() ? 1 : value.size());
  H5Tset_strpad(t, H5T_STR_NULLTERM);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = CheckId(H5Acreate_by_name(file, object.c_str(), name.c_str(), t, sp, H5P_DEFAULT,
                                      H5P_DEFAULT, H5P_DEFAULT),
                    "attribute " + object + ":" + name);
  std::string v = value.empty() ? std::string(1, '\0') : value;
  Check(H5Awrite(a, t, v.data()), "write attribute " + name);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

void WriteAttr(hid_t file, const std::string& object, const std::string& name, double value) {
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = CheckId(H5Acreate_by_name(file, object.c_str(), name.c_str(), H5T_NATIVE_DOUBLE, sp,
                                      H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                    "attribute " + object + ":" + name);
  Check(H5Awrite(a, H5T_NATIVE_DOUBLE, &value), "write attribute " + name);
  H5Aclose(a);
  H5Sclose(sp);
}

std::string ReadAttrString(hid_t file, const std::string& object, const std::string& name) {
  hid_t a = CheckId(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                    "no attribute " + object + ":" + name);
  hid_t t = H5Aget_type(a);
  size_t n = H5Tget_size(t);
  std::string s(n, '\0');
  hid_t mt = H5Tcopy(H5T_C_S1);
  H5Tset_size(mt, n);
  Check(H5Aread(a, mt, s.data()), "read attribute " + name);
  H5Tclose(mt);
  H5Tclose(t);
  H5Aclose(a);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

double ReadAttrDouble(hid_t file, const std::string& object, const std::string& name) {
  hid_t a = CheckId(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                    "no attribute " + object + ":" + name);
  double v = 0;
  Check(H5Aread(a, H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
  H5Aclose(a);
  return v;
}

namespace {
/// A fixed 1D dataset of `file_type`, written from memory of `mem_type`.
void Write1D(hid_t file, const std::string& path, hid_t file_type, hid_t mem_type, const void* data,
             size_t n) {
  hsize_t d = n;
  hid_t sp = H5Screate_simple(1, &d, nullptr);
  hid_t ds =
      CheckId(H5Dcreate2(file, path.c_str(), file_type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
              "create " + path);
  if (n)
    CheckWrite(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + path, ds);
  H5Dclose(ds);
  H5Sclose(sp);
}
}  // namespace

void WriteVector(hid_t file, const std::string& path, const std::vector<double>& v) {
  Write1D(file, path, H5T_NATIVE_DOUBLE, H5T_NATIVE_DOUBLE, v.data(), v.size());
}

void WriteVector(hid_t file, const std::string& path, const std::vector<int32_t>& v) {
  Write1D(file, path, H5T_STD_I32LE, H5T_NATIVE_INT32, v.data(), v.size());
}

bool DeflateAvailable() {
  if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) return false;
  unsigned int info = 0;
  if (H5Zget_filter_info(H5Z_FILTER_DEFLATE, &info) < 0) return false;
  return (info & H5Z_FILTER_CONFIG_ENCODE_ENABLED) && (info & H5Z_FILTER_CONFIG_DECODE_ENABLED);
}

Series::Series(hid_t file, const std::string& path, int width, const std::string& units,
               const SeriesOptions& options)
    : width_(width) {
  if (options.deflate < 0 || options.deflate > 9)
    throw std::runtime_error("HDF5: deflate level " + std::to_string(options.deflate) + " for " +
                             path + " (allowed 0 ... 9)");
  if (options.deflate > 0 && !DeflateAvailable())
    throw std::runtime_error("HDF5: this HDF5 library has no deflate (zlib) filter: write " + path +
                             " with deflate = 0");
  const int rank = width > 0 ? 2 : 1;
  const int64_t row_bytes = static_cast<int64_t>(sizeof(double)) * std::max(1, width);
  hsize_t dims[2] = {0, static_cast<hsize_t>(width)};
  hsize_t maxd[2] = {H5S_UNLIMITED, static_cast<hsize_t>(width)};
  hsize_t chunk[2] = {static_cast<hsize_t>(std::max<int64_t>(1, options.chunk_bytes / row_bytes)),
                      static_cast<hsize_t>(width)};
  hid_t sp = H5Screate_simple(rank, dims, maxd);
  hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
  Check(H5Pset_chunk(pl, rank, chunk), "chunk " + path);
  if (options.deflate > 0) {
    Check(H5Pset_shuffle(pl), "shuffle filter " + path);
    Check(H5Pset_deflate(pl, static_cast<unsigned>(options.deflate)), "deflate filter " + path);
  }
  ds_ = CheckId(H5Dcreate2(file, path.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, pl, H5P_DEFAULT),
                "create " + path);
  H5Pclose(pl);
  H5Sclose(sp);
  if (!units.empty()) WriteAttr(file, path, "units", units);
}

Series::Series(Series&& o) noexcept : ds_(o.ds_), width_(o.width_), rows_(o.rows_) { o.ds_ = -1; }

Series::~Series() {
  if (ds_ >= 0) H5Dclose(ds_);
}

void Series::Append(const double* rows, int64_t n) {
  if (n <= 0) return;
  const int rank = width_ > 0 ? 2 : 1;
  hsize_t dims[2] = {static_cast<hsize_t>(rows_ + n), static_cast<hsize_t>(width_)};
  errno = 0;
  CheckWrite(H5Dset_extent(ds_, dims), "extend", ds_);
  hid_t fs = H5Dget_space(ds_);
  hsize_t start[2] = {static_cast<hsize_t>(rows_), 0};
  hsize_t count[2] = {static_cast<hsize_t>(n), static_cast<hsize_t>(width_)};
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hid_t ms = H5Screate_simple(rank, count, nullptr);
  CheckWrite(H5Dwrite(ds_, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, rows), "append", ds_);
  H5Sclose(ms);
  H5Sclose(fs);
  rows_ += n;
}

std::vector<double> Read(hid_t file, const std::string& path, std::vector<int64_t>* dims) {
  hid_t ds = CheckId(H5Dopen2(file, path.c_str(), H5P_DEFAULT), "no dataset " + path);
  hid_t sp = H5Dget_space(ds);
  int rank = H5Sget_simple_extent_ndims(sp);
  std::vector<hsize_t> d(rank > 0 ? rank : 1, 1);
  H5Sget_simple_extent_dims(sp, d.data(), nullptr);
  size_t n = 1;
  for (int i = 0; i < rank; ++i) n *= d[i];
  std::vector<double> v(n);
  if (n)
    Check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + path);
  if (dims) dims->assign(d.begin(), d.begin() + rank);
  H5Sclose(sp);
  H5Dclose(ds);
  return v;
}

std::vector<double> ReadRow(hid_t file, const std::string& path, int64_t row) {
  hid_t ds = CheckId(H5Dopen2(file, path.c_str(), H5P_DEFAULT), "no dataset " + path);
  hid_t sp = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(sp);
  hsize_t d[2] = {0, 1};
  if (rank == 1 || rank == 2) H5Sget_simple_extent_dims(sp, d, nullptr);
  if ((rank != 1 && rank != 2) || row < 0 || static_cast<hsize_t>(row) >= d[0]) {
    H5Sclose(sp);
    H5Dclose(ds);
    throw std::runtime_error(path + ": no row " + std::to_string(row) + " (rank " +
                             std::to_string(rank) + ", " + std::to_string(d[0]) + " rows)");
  }
  const hsize_t start[2] = {static_cast<hsize_t>(row), 0}, count[2] = {1, rank == 2 ? d[1] : 1};
  H5Sselect_hyperslab(sp, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hid_t mem = H5Screate_simple(1, &count[1], nullptr);
  std::vector<double> v(count[1]);
  const herr_t e = H5Dread(ds, H5T_NATIVE_DOUBLE, mem, sp, H5P_DEFAULT, v.data());
  H5Sclose(mem);
  H5Sclose(sp);
  H5Dclose(ds);
  Check(e, "read " + path + " row " + std::to_string(row));
  return v;
}

}  // namespace gleb::h5
