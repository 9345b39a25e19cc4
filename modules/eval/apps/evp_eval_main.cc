// evp-eval: trajectory accuracy (ATE, RPE) against ground truth. See evp/eval/cli.h.
#include <iostream>
#include <string>
#include <vector>

#include "evp/eval/cli.h"
#include "evp/eval_lcm/lcmlog_reader.h"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  evp::eval::ReaderRegistry readers = evp::eval::ReaderRegistry::WithBuiltins();
  readers.Add("lcmlog", evp::eval_lcm::MakeLcmLogReader());
  return evp::eval::RunEvalCommand(args, readers, std::cout, std::cerr);
}
