#include "common/main_util.hpp"
#include "logger_node/logger.hpp"

int main(int argc, char** argv) {
  return gleb::NodeMain("logger_node", argc, argv, gleb::logger::RunLoggerNode);
}
