#pragma once
/// The evp-eval command line as a library function, so tests run the whole program in-process.
///
///   evp-eval ate --gt FILE --est FILE [--gt-format F] [--est-format F] [--gt-times FILE]
///                [--est-times FILE] [--align none|se3|sim3] [--max-dt S] [--offset S]
///                [--plot OUT.png] [--json OUT.json] [--title TEXT]
///   evp-eval rpe (same inputs) [--delta D] [--delta-unit m|s|frames] [--step N] [--align ...]

#include <iosfwd>
#include <string>
#include <vector>

#include "evp/eval/trajectory.h"

namespace evp::eval {

/// Exit codes of evp-eval.
enum ExitCode {
  kExitOk = 0,
  kExitBadInput = 1,  ///< the files cannot be evaluated (malformed, degenerate): EvalError
  kExitUsage = 2,     ///< bad command line
};

/// Runs one evp-eval command. `args` excludes the program name. Results go to `out`, errors (one
/// clear line, "evp-eval: ...") to `err`. Never throws.
int RunEvalCommand(const std::vector<std::string>& args, const ReaderRegistry& readers,
                   std::ostream& out, std::ostream& err);

/// The usage text.
std::string EvalUsage(const ReaderRegistry& readers);

}  // namespace evp::eval
