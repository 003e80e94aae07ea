#include "common/main_util.hpp"
#include "coordinator/coordinator.hpp"

int main(int argc, char** argv) {
  return gleb::NodeMain("coordinator", argc, argv, [](gleb::Bus* bus, const gleb::Scene& s) {
    return gleb::RunCoordinator(bus, s, gleb::CoordinatorOptions{});
  });
}
