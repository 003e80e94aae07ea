#include "common/main_util.hpp"
#include "dem_node/node.hpp"

int main(int argc, char** argv) {
  return gleb::NodeMain("dem_node", argc, argv, gleb::dem::RunDemNode);
}
