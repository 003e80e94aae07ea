#pragma once
/// Checkpoints for exact restart (docs/checkpoint.md). Every node writes, at the window
/// boundaries k = m * output.checkpoint_interval / window, the whole state it needs to compute
/// window k on as if it had never stopped, to DIR/step_<k>/<node>.ckpt (DIR: the output file's
/// stem + ".ckpt"). A checkpoint is complete when every node of the run has written its file;
/// `run_scene.sh --resume` continues from the last complete one, and the resumed run's HDF5 is
/// bitwise the uninterrupted run's (every dataset; attributes but run_id and resumed_at).
///
/// A file is a flat sequence of named, typed arrays after a header (magic, format version, the
/// scene hash, the step, the node). Reader::Get checks each name, element size and count in
/// order, so a file of another build or scene is refused with the first difference named.
/// Files are written under a temporary name, fsync'ed and renamed: a checkpoint file is whole
/// or absent.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace gleb {

struct Scene;

namespace ckpt {

/// The checkpoint directory of a scene's run: "dir/stem.ckpt" for output "dir/stem.h5".
std::string Dir(const Scene& s);
/// The file of `node` for the boundary before window `step`.
std::string NodeFile(const Scene& s, int64_t step, const std::string& node);
/// True if `step` is a checkpoint boundary (after window step - 1, before window step) of the
/// scene (never 0 or the end: those need none).
bool IsCheckpointStep(const Scene& s, int64_t step);
/// The largest boundary at which every node in `nodes` has written its file (and the scene
/// hashes agree), or -1 if none. Scans DIR only.
int64_t LastComplete(const Scene& s, const std::vector<std::string>& nodes);
/// Removes `node`'s files of boundaries older than the two before `step` (a crash while the
/// others are still writing `step` leaves the last complete one in place).
void Prune(const Scene& s, int64_t step, const std::string& node);

/// Tag of the in-memory checkpoints: the same format in a byte buffer instead of a file (the
/// implicit coupling's window rollback, launch/implicit.hpp).
struct InMemory {};

class Writer {
 public:
  Writer(const Scene& s, int64_t step, const std::string& node);
  /// A checkpoint kept in memory: Release() instead of Commit().
  Writer(InMemory, const Scene& s, int64_t step, const std::string& node);
  template <class T>
  void Put(const std::string& name, const T* p, size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    Tag(name, sizeof(T), n);
    Append(p, n * sizeof(T));
  }
  template <class V>
  void Vec(const std::string& name, const V& v) {
    Put(name, v.data(), v.size());
  }
  template <class T>
  void Scalar(const std::string& name, const T& v) {
    Put(name, &v, 1);
  }
  void Str(const std::string& name, const std::string& v) { Put(name, v.data(), v.size()); }
  /// Writes the file (temporary name, fsync, rename); throws naming the path and errno.
  /// Logs the first commit of each node of the process (its size and time) on stderr.
  void Commit();
  /// The bytes of an in-memory checkpoint (header and arrays), for Reader(InMemory, ...).
  std::vector<char> Release() { return std::move(buf_); }

 private:
  void Header(const Scene& s, int64_t step, const std::string& node);
  void Tag(const std::string& name, size_t size, size_t n);
  void Append(const void* p, size_t bytes) {
    const size_t at = buf_.size();
    buf_.resize(at + bytes);
    if (bytes) std::memcpy(buf_.data() + at, p, bytes);
  }
  std::string path_, node_;
  std::vector<char> buf_;
};

class Reader {
 public:
  /// Reads and checks the header (the scene's hash, `step`, `node`); throws naming the file.
  Reader(const Scene& s, int64_t step, const std::string& node);
  /// Reads what Writer(InMemory, ...).Release() gave, with the same header checks.
  Reader(InMemory, const Scene& s, int64_t step, const std::string& node,
         const std::vector<char>& bytes);
  template <class T>
  void Get(const std::string& name, T* p, size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    const size_t have = Tag(name, sizeof(T));
    if (have != n)
      Fail("'" + name + "' holds " + std::to_string(have) + " values, this run has " +
           std::to_string(n));
    const char* src = Take(n * sizeof(T));
    if (n) std::memcpy(reinterpret_cast<char*>(p), src, n * sizeof(T));
  }
  /// Resizes v to what the file holds.
  template <class V>
  void Vec(const std::string& name, V* v) {
    using T = typename V::value_type;
    static_assert(std::is_trivially_copyable_v<T>);
    const size_t n = Tag(name, sizeof(T));
    v->resize(n);
    const char* src = Take(n * sizeof(T));
    if (n) std::memcpy(reinterpret_cast<char*>(v->data()), src, n * sizeof(T));
  }
  template <class T>
  T Scalar(const std::string& name) {
    T v{};
    Get(name, &v, 1);
    return v;
  }
  std::string Str(const std::string& name) {
    std::string v;
    Vec(name, &v);
    return v;
  }
  /// Throws unless everything was read.
  void Done();
  const std::string& path() const { return path_; }

 private:
  size_t Tag(const std::string& name, size_t size);
  const char* Take(size_t bytes);
  [[noreturn]] void Fail(const std::string& why) const;
  void CheckHeader(const Scene& s, int64_t step, const std::string& node);
  std::string path_;
  std::vector<char> buf_;
  size_t at_ = 0;
};

}  // namespace ckpt
}  // namespace gleb
