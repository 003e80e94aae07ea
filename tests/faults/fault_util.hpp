#pragma once
// What the fault tests share: a shell command's exit code and output, a file's whole contents
// (every dataset's bytes and attribute's value), a shipped scene copied under a directory, the
// launcher's command line there.
#include <hdf5.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/h5.hpp"
#include "common/scene.hpp"

namespace gleb::faults {

namespace fs = std::filesystem;
inline const std::string kSrc = GLEB_SOURCE_DIR, kBuild = GLEB_BUILD_DIR;

struct ShellRun {
  int rc;
  std::string out;
};

inline ShellRun Shell(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), out};
}

/// Every dataset's bytes and every attribute's value of an HDF5 file, by "path" and
/// "path@name" (attributes as text: strings as they are, numbers with 17 digits).
inline std::map<std::string, std::string> Contents(const std::string& path) {
  auto f = h5::File::Open(path);
  std::map<std::string, H5O_type_t> objects = {{"/", H5O_TYPE_GROUP}};
  H5Ovisit2(
      f.id(), H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        if (std::string(name) != ".")
          (*static_cast<std::map<std::string, H5O_type_t>*>(data))[std::string("/") + name] =
              info->type;
        return 0;
      },
      &objects, H5O_INFO_BASIC);
  std::map<std::string, std::string> out;
  for (const auto& [p, type] : objects) {
    const hid_t o = H5Oopen(f.id(), p.c_str(), H5P_DEFAULT);
    if (type == H5O_TYPE_DATASET) {
      const hid_t ft = H5Dget_type(o), mt = H5Tget_native_type(ft, H5T_DIR_ASCEND);
      const hid_t sp = H5Dget_space(o);
      const size_t n = static_cast<size_t>(H5Sget_simple_extent_npoints(sp));
      std::string bytes(n * H5Tget_size(mt), '\0');
      if (n) H5Dread(o, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
      out[p] = bytes;
      H5Sclose(sp);
      H5Tclose(mt);
      H5Tclose(ft);
    }
    H5O_info_t info;
    H5Oget_info2(o, &info, H5O_INFO_NUM_ATTRS);
    for (hsize_t i = 0; i < info.num_attrs; ++i) {
      char an[256];
      H5Aget_name_by_idx(o, ".", H5_INDEX_NAME, H5_ITER_INC, i, an, sizeof an, H5P_DEFAULT);
      const hid_t a = H5Aopen(o, an, H5P_DEFAULT), t = H5Aget_type(a);
      const bool str = H5Tget_class(t) == H5T_STRING;
      H5Tclose(t);
      H5Aclose(a);
      if (str) {
        out[p + "@" + an] = h5::ReadAttrString(f.id(), p, an);
      } else {
        char b[64];
        std::snprintf(b, sizeof b, "%.17g", h5::ReadAttrDouble(f.id(), p, an));
        out[p + "@" + an] = b;
      }
    }
    H5Oclose(o);
  }
  return out;
}

/// A scene from a shipped one, as `name`.toml in `dir` writing out/`name`.h5 there.
inline void WriteScene(const fs::path& dir, const std::string& shipped, const std::string& name,
                       const std::vector<std::pair<std::string, std::string>>& edits) {
  fs::create_directories(dir);
  std::string t = ReadTextFile(kSrc + "/scenes/" + shipped + ".toml");
  t = ReplaceLine(t, "file = \"out/" + shipped + ".h5\"", "file = \"out/" + name + ".h5\"");
  for (const auto& [k, v] : edits) t = ReplaceLine(t, k, v);
  std::ofstream(dir / (name + ".toml")) << t;
}

inline std::string Launch(const fs::path& dir, const std::string& opts, const std::string& name) {
  return "cd " + dir.string() + " && " + kSrc + "/launch/run_scene.sh --quiet --build " + kBuild +
         " " + opts + " " + name + ".toml";
}

}  // namespace gleb::faults
