#pragma once
/// Small RAII helpers over the HDF5 C API: files, groups, attributes, and appendable
/// chunked datasets of doubles (1D or rows of fixed width). Errors throw std::runtime_error.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace gleb::h5 {

class File {
 public:
  static File Create(const std::string& path);  ///< truncates
  static File Open(const std::string& path);    ///< read-only
  File(File&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  File& operator=(File&&) = delete;
  ~File();
  hid_t id() const { return id_; }
  void Flush();
  /// Flushes and closes; throws if either fails (naming a full disk), leaving the file to the
  /// destructor, which closes it without a word.
  void Close();

 private:
  explicit File(hid_t id) : id_(id) {}
  hid_t id_ = -1;
};

/// Creates the group path (like mkdir -p).
void MakeGroups(hid_t file, const std::string& path);
void WriteAttr(hid_t file, const std::string& object, const std::string& name,
               const std::string& value);
void WriteAttr(hid_t file, const std::string& object, const std::string& name, double value);
std::string ReadAttrString(hid_t file, const std::string& object, const std::string& name);
double ReadAttrDouble(hid_t file, const std::string& object, const std::string& name);
/// Writes a fixed 1D dataset.
void WriteVector(hid_t file, const std::string& path, const std::vector<double>& v);
/// Writes a fixed 1D dataset of 32-bit integers.
void WriteVector(hid_t file, const std::string& path, const std::vector<int32_t>& v);

/// True if this HDF5 library can encode and decode the deflate (zlib) filter
/// (H5Zfilter_avail and H5Zget_filter_info).
bool DeflateAvailable();

/// How a Series is stored.
struct SeriesOptions {
  /// 0: no filters; 1..9: the shuffle filter, then deflate at this level, on every chunk.
  /// Filters are lossless: the values read back are bitwise the values appended.
  int deflate = 0;
  /// Bytes per chunk the row count aims at (whole rows, at least one). Kept below HDF5's
  /// default 1 MiB chunk cache per dataset, so that a chunk being filled stays in the cache
  /// (a chunk larger than the cache is read, decompressed and recompressed at every append),
  /// and small, since a flush compresses every partly filled chunk again (docs/hdf5_layout.md).
  int64_t chunk_bytes = 16 * 1024;
};

/// An extendible dataset of rows of `width` doubles (width 0: 1D), chunked along rows.
class Series {
 public:
  Series(hid_t file, const std::string& path, int width, const std::string& units,
         const SeriesOptions& options = {});
  Series(Series&& o) noexcept;
  ~Series();
  void Append(const double* row) { Append(row, 1); }
  /// Appends `n` rows (n * max(1, width) doubles, row after row) in one write.
  void Append(const double* rows, int64_t n);
  int64_t rows() const { return rows_; }

 private:
  hid_t ds_ = -1;
  int width_;
  int64_t rows_ = 0;
};

/// Reads a whole dataset of doubles; dims returned in `dims`.
std::vector<double> Read(hid_t file, const std::string& path, std::vector<int64_t>* dims = nullptr);
/// Reads row `row` of a 2D dataset of doubles (its width), or element `row` of a 1D one;
/// a row out of range throws, naming the dataset and its row count.
std::vector<double> ReadRow(hid_t file, const std::string& path, int64_t row);
bool Exists(hid_t file, const std::string& path);

}  // namespace gleb::h5
