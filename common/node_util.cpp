#include "common/node_util.hpp"

#include <cstdio>

namespace gleb {

void DropCounter::Drop(const std::string& channel, const std::string& reason) {
  ++count_;
  if (count_ <= 5 || count_ % 1000 == 0)
    Log(node_, "dropped a message on " + channel + ": " + reason + " (" + std::to_string(count_) +
                   " dropped so far)");
}

void Log(const std::string& node, const std::string& text) {
  std::fprintf(stderr, "[%s] %s\n", node.c_str(), text.c_str());
  std::fflush(stderr);
}

}  // namespace gleb
