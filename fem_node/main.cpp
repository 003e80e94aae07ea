#include "common/main_util.hpp"
#include "fem_node/node.hpp"

int main(int argc, char** argv) {
  return gleb::NodeMain("fem_node", argc, argv, gleb::fem::RunFemNode);
}
