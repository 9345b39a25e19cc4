// evp-eval: trajectory accuracy (ATE, RPE) against ground truth. See evp/eval/cli.h.
#include <iostream>
#include <string>
#include <vector>

#include "evp/eval/cli.h"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  return evp::eval::RunEvalCommand(args, evp::eval::ReaderRegistry::WithBuiltins(), std::cout,
                                   std::cerr);
}
