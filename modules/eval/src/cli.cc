#include "evp/eval/cli.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <ostream>
#include <set>

#include "evp/eval/json.h"
#include "evp/eval/metrics.h"
#include "evp/eval/plot.h"

namespace evp::eval {

namespace {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Args {
  std::string command;
  std::map<std::string, std::string> values;
  bool Has(const std::string& k) const { return values.count(k) > 0; }
  std::string Get(const std::string& k, const std::string& def = "") const {
    const auto it = values.find(k);
    return it == values.end() ? def : it->second;
  }
  double Number(const std::string& k, double def) const {
    if (!Has(k)) return def;
    const std::string s = Get(k);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || !std::isfinite(v)) {
      throw UsageError("--" + k + ": not a number: '" + s + "'");
    }
    return v;
  }
};

const std::set<std::string> kCommon = {"gt",       "est",       "gt-format",  "est-format",
                                       "gt-times", "est-times", "gt-channel", "est-channel",
                                       "align",    "max-dt",    "offset",     "plot",
                                       "json",     "title",     "plot-plane"};
const std::set<std::string> kRpeOnly = {"delta", "delta-unit", "step"};

Args Parse(const std::vector<std::string>& args) {
  Args a;
  if (args.empty()) throw UsageError("missing command (ate or rpe)");
  a.command = args[0];
  if (a.command != "ate" && a.command != "rpe") {
    throw UsageError("unknown command '" + a.command + "' (ate or rpe)");
  }
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& s = args[i];
    if (s.rfind("--", 0) != 0) throw UsageError("unexpected argument '" + s + "'");
    std::string key = s.substr(2), value;
    const std::size_t eq = key.find('=');
    if (eq != std::string::npos) {
      value = key.substr(eq + 1);
      key = key.substr(0, eq);
    } else {
      if (i + 1 >= args.size()) throw UsageError("--" + key + " needs a value");
      value = args[++i];
    }
    if (!kCommon.count(key) && !(a.command == "rpe" && kRpeOnly.count(key))) {
      throw UsageError("unknown option --" + key + " for '" + a.command + "'");
    }
    if (a.values.count(key)) throw UsageError("--" + key + " given twice");
    a.values[key] = value;
  }
  if (!a.Has("gt")) throw UsageError("--gt FILE is required");
  if (!a.Has("est")) throw UsageError("--est FILE is required");
  return a;
}

TrajectoryInput Input(const Args& a, const std::string& which) {
  TrajectoryInput in;
  in.path = a.Get(which);
  in.format = a.Get(which + "-format", "tum");
  in.times_path = a.Get(which + "-times");
  in.channel = a.Get(which + "-channel");
  return in;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw EvalError(path + ": cannot write");
}

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

std::string Matrix(const Eigen::Matrix3d& m) {
  std::string s = "[";
  for (int r = 0; r < 3; ++r) {
    s += r ? ", [" : "[";
    for (int c = 0; c < 3; ++c) s += (c ? ", " : "") + JsonNumber(m(r, c));
    s += "]";
  }
  return s + "]";
}

void AddStats(JsonObject* j, const std::string& prefix, const std::string& unit,
              const ErrorStats& s) {
  j->Add(prefix + "rmse" + unit, s.rmse)
      .Add(prefix + "mean" + unit, s.mean)
      .Add(prefix + "median" + unit, s.median)
      .Add(prefix + "std" + unit, s.std)
      .Add(prefix + "min" + unit, s.min)
      .Add(prefix + "max" + unit, s.max);
}

void WarnRenormalized(const Trajectory& t, std::ostream& err) {
  if (t.renormalized == 0) return;
  err << "evp-eval: warning: " << t.name << ": " << t.renormalized
      << " quaternions were not unit (worst |norm - 1| = " << t.worst_norm_error
      << "); normalized\n";
}

int RunAte(const Args& a, const ReaderRegistry& readers, std::ostream& out, std::ostream& err) {
  AteOptions o;
  o.max_dt_s = a.Number("max-dt", o.max_dt_s);
  o.offset_s = a.Number("offset", o.offset_s);
  if (o.max_dt_s < 0) throw UsageError("--max-dt must be >= 0");
  try {
    o.align = ParseAlignment(a.Get("align", "se3"));
  } catch (const EvalError& e) {
    throw UsageError(std::string("--align: ") + e.what());
  }
  const Trajectory gt = readers.Read(Input(a, "gt"));
  const Trajectory est = readers.Read(Input(a, "est"));
  WarnRenormalized(gt, err);
  WarnRenormalized(est, err);
  const AteResult r = ComputeAte(gt, est, o);
  out << "pairs: " << r.error_m.count << " (ground truth " << r.gt_poses << " poses, estimate "
      << r.est_poses << " poses, max_dt " << o.max_dt_s << " s)\n";
  out << "alignment: " << AlignmentName(r.align) << ", scale " << Fmt("%.6f", r.gt_from_est.scale)
      << "\n";
  out << "ATE RMSE: " << Fmt("%.6f", r.error_m.rmse) << " m\n";
  out << "mean: " << Fmt("%.6f", r.error_m.mean) << " m\n";
  out << "median: " << Fmt("%.6f", r.error_m.median) << " m\n";
  out << "std: " << Fmt("%.6f", r.error_m.std) << " m\n";
  out << "min: " << Fmt("%.6f", r.error_m.min) << " m\n";
  out << "max: " << Fmt("%.6f", r.error_m.max) << " m\n";
  out << "ground-truth path: " << Fmt("%.3f", r.gt_length_m) << " m over "
      << Fmt("%.3f", r.duration_s) << " s (ATE RMSE "
      << Fmt("%.3f", r.gt_length_m > 0 ? 100.0 * r.error_m.rmse / r.gt_length_m : NAN)
      << " % of it)\n";
  if (a.Has("json")) {
    JsonObject j;
    j.Add("metric", "ate").Add("gt", a.Get("gt")).Add("est", a.Get("est"));
    j.Add("align", AlignmentName(r.align)).Add("scale", r.gt_from_est.scale);
    j.Add("pairs", r.error_m.count).Add("gt_poses", r.gt_poses).Add("est_poses", r.est_poses);
    j.Add("max_dt_s", o.max_dt_s).Add("offset_s", o.offset_s);
    AddStats(&j, "", "_m", r.error_m);
    j.Add("gt_length_m", r.gt_length_m).Add("duration_s", r.duration_s);
    j.AddRaw("rotation", Matrix(r.gt_from_est.rotation));
    j.Add("translation", std::vector<double>(r.gt_from_est.translation.data(),
                                             r.gt_from_est.translation.data() + 3));
    WriteText(a.Get("json"), j.Str());
  }
  if (a.Has("plot")) {
    WritePng(a.Get("plot"),
             RenderAteFigure(r, a.Get("title", "ATE: " + a.Get("est") + " vs " + a.Get("gt")),
                             a.Get("plot-plane", "xy")));
  }
  return kExitOk;
}

int RunRpe(const Args& a, const ReaderRegistry& readers, std::ostream& out, std::ostream& err) {
  RpeOptions o;
  o.max_dt_s = a.Number("max-dt", o.max_dt_s);
  o.offset_s = a.Number("offset", o.offset_s);
  o.delta = a.Number("delta", o.delta);
  const double step = a.Number("step", o.step);
  if (step < 1 || step != std::floor(step)) throw UsageError("--step must be a whole number >= 1");
  o.step = int(step);
  if (!(o.delta > 0)) throw UsageError("--delta must be > 0");
  if (o.max_dt_s < 0) throw UsageError("--max-dt must be >= 0");
  try {
    o.unit = ParseDeltaUnit(a.Get("delta-unit", "m"));
    o.align = ParseAlignment(a.Get("align", "none"));
  } catch (const EvalError& e) {
    throw UsageError(e.what());
  }
  const Trajectory gt = readers.Read(Input(a, "gt"));
  const Trajectory est = readers.Read(Input(a, "est"));
  WarnRenormalized(gt, err);
  WarnRenormalized(est, err);
  const RpeResult r = ComputeRpe(gt, est, o);
  out << "pairs: " << r.pairs << ", segments: " << r.trans_m.count << " (delta " << o.delta << " "
      << DeltaUnitName(o.unit) << ", step " << o.step << ")\n";
  out << "scale: " << Fmt("%.6f", r.scale) << " (" << AlignmentName(o.align) << ")\n";
  out << "RPE translation: " << Fmt("%.4f", r.trans_percent) << " %\n";
  out << "RPE rotation: " << Fmt("%.6f", r.rot_deg_per_m) << " deg/m\n";
  out << "translation error: RMSE " << Fmt("%.6f", r.trans_m.rmse) << " m, mean "
      << Fmt("%.6f", r.trans_m.mean) << " m, median " << Fmt("%.6f", r.trans_m.median) << " m, max "
      << Fmt("%.6f", r.trans_m.max) << " m\n";
  out << "rotation error: RMSE " << Fmt("%.6f", r.rot_deg.rmse) << " deg, mean "
      << Fmt("%.6f", r.rot_deg.mean) << " deg, median " << Fmt("%.6f", r.rot_deg.median)
      << " deg, max " << Fmt("%.6f", r.rot_deg.max) << " deg\n";
  if (a.Has("json")) {
    JsonObject j;
    j.Add("metric", "rpe").Add("gt", a.Get("gt")).Add("est", a.Get("est"));
    j.Add("delta", o.delta).Add("delta_unit", DeltaUnitName(o.unit)).Add("step", o.step);
    j.Add("align", AlignmentName(o.align)).Add("scale", r.scale);
    j.Add("pairs", r.pairs).Add("segments", r.trans_m.count);
    j.Add("normalized_segments", r.normalized_segments);
    j.Add("trans_percent", r.trans_percent).Add("rot_deg_per_m", r.rot_deg_per_m);
    AddStats(&j, "trans_", "_m", r.trans_m);
    AddStats(&j, "rot_", "_deg", r.rot_deg);
    WriteText(a.Get("json"), j.Str());
  }
  if (a.Has("plot")) {
    WritePng(a.Get("plot"),
             RenderRpeFigure(r, a.Get("title", "RPE: " + a.Get("est") + " vs " + a.Get("gt"))));
  }
  return kExitOk;
}

}  // namespace

std::string EvalUsage(const ReaderRegistry& readers) {
  return "usage:\n"
         "  evp-eval ate --gt FILE --est FILE [--gt-format F] [--est-format F]\n"
         "               [--gt-times FILE] [--est-times FILE] [--align none|se3|sim3 (se3)]\n"
         "               [--max-dt S (0.01)] [--offset S (0)] [--plot OUT.png] [--json OUT.json]\n"
         "               [--title TEXT] [--plot-plane xy|xz|yz (xy)]\n"
         "  evp-eval rpe (the same inputs) [--delta D (10)] [--delta-unit m|s|frames (m)]\n"
         "               [--step N (1; KITTI uses 10)] [--align none|sim3 (none)]\n"
         "formats (--gt-format / --est-format, default tum):\n" +
         readers.Describe() +
         "exit status: 0 ok, 1 input that cannot be evaluated, 2 bad command line\n";
}

int RunEvalCommand(const std::vector<std::string>& args, const ReaderRegistry& readers,
                   std::ostream& out, std::ostream& err) {
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h" || args[0] == "help")) {
    out << EvalUsage(readers);
    return kExitOk;
  }
  try {
    const Args a = Parse(args);
    return a.command == "ate" ? RunAte(a, readers, out, err) : RunRpe(a, readers, out, err);
  } catch (const UsageError& e) {
    err << "evp-eval: " << e.what() << "\n" << EvalUsage(readers);
    return kExitUsage;
  } catch (const EvalError& e) {
    err << "evp-eval: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    err << "evp-eval: " << e.what() << "\n";
    return kExitBadInput;
  }
}

}  // namespace evp::eval
