#include "evp/procman/sheriff_core.h"

#include <algorithm>

#include "evp/common/time.h"

namespace evp::procman {

SheriffCore::SheriffCore(const Config& config, const std::string& default_deputy,
                         std::string sheriff_id, bool observer)
    : sheriff_id_(std::move(sheriff_id)), observer_(observer) {
  for (const CommandSpec& spec : config.commands) {
    SheriffCommand c;
    c.spec = spec;
    if (c.spec.deputy.empty()) c.spec.deputy = default_deputy;
    commands_.push_back(std::move(c));
  }
}

bool SheriffCore::HandleInfo(const procman_lcm::deputy_info_t& info, int64_t now_wall_us) {
  if (now_wall_us - info.utime > max_info_age_us) return false;
  if (!deputies_.count(info.deputy_id)) dirty_ = true;  // first orders to a new deputy
  deputies_[info.deputy_id] = MonotonicUs();
  bool changed = false;
  for (SheriffCommand& c : commands_) {
    if (c.spec.deputy != info.deputy_id) continue;
    const SheriffCmdState before = c.state;
    const std::string status_before = c.Status();
    const procman_lcm::cmd_status_t* found = nullptr;
    for (const auto& s : info.cmds) {
      if (s.cmd.command_id == c.spec.id) found = &s;
    }
    if (found) {
      SheriffApplyReport(&c.state, found->pid, found->actual_runid, found->exit_code,
                         c.spec.auto_respawn);
      c.cpu_usage = found->cpu_usage;
      c.mem_rss_bytes = found->mem_rss_bytes;
      c.mem_vsize_bytes = found->mem_vsize_bytes;
    } else {
      c.state.reported = false;
      c.state.pid = 0;
      c.state.actual_runid = 0;
      c.cpu_usage = 0;
      c.mem_rss_bytes = 0;
      c.mem_vsize_bytes = 0;
    }
    if (c.state.desired_runid != before.desired_runid ||
        c.state.force_quit != before.force_quit) {
      dirty_ = true;
    }
    changed = changed || c.Status() != status_before || c.state.pid != before.pid ||
              c.state.actual_runid != before.actual_runid;
  }
  return changed;
}

std::optional<std::string> SheriffCore::HandleOrders(const procman_lcm::orders_t& orders) {
  if (orders.sheriff_id == sheriff_id_) return std::nullopt;
  if (observer_) {
    for (SheriffCommand& c : commands_) {
      if (c.spec.deputy != orders.deputy_id) continue;
      for (const auto& d : orders.cmds) {
        if (d.cmd.command_id != c.spec.id) continue;
        c.state.desired_runid = d.desired_runid;
        c.state.force_quit = d.force_quit;
      }
    }
  }
  return orders.sheriff_id;
}

void SheriffCore::HandleOutput(const procman_lcm::output_t& output) {
  for (std::size_t i = 0; i < output.command_ids.size() && i < output.text.size(); ++i) {
    for (SheriffCommand& c : commands_) {
      if (c.spec.deputy != output.deputy_id || c.spec.id != output.command_ids[i]) continue;
      const std::string& text = output.text[i];
      std::size_t end = text.size();
      while (end > 0) {
        while (end > 0 && (text[end - 1] == '\n' || text[end - 1] == '\r')) --end;
        std::size_t begin = text.rfind('\n', end == 0 ? 0 : end - 1);
        begin = begin == std::string::npos ? 0 : begin + 1;
        std::string line = text.substr(begin, end - begin);
        const std::size_t cr = line.rfind('\r');
        if (cr != std::string::npos) line = line.substr(cr + 1);
        if (!line.empty()) {
          c.last_output_line = line;
          break;
        }
        end = begin;
      }
    }
  }
}

std::vector<SheriffCommand*> SheriffCore::Match(ScriptAction::Target target,
                                                const std::string& name) {
  std::vector<SheriffCommand*> out;
  for (SheriffCommand& c : commands_) {
    const bool match = target == ScriptAction::Target::kEverything ||
                       (target == ScriptAction::Target::kCmd && c.spec.id == name) ||
                       (target == ScriptAction::Target::kGroup && GroupMatches(c.spec.group, name));
    if (match) out.push_back(&c);
  }
  return out;
}

int SheriffCore::Apply(ScriptAction::Kind kind, ScriptAction::Target target,
                       const std::string& name) {
  int n = 0;
  for (SheriffCommand* c : Match(target, name)) {
    switch (kind) {
      case ScriptAction::Kind::kStart: SheriffStart(&c->state); break;
      case ScriptAction::Kind::kStop: SheriffStop(&c->state); break;
      case ScriptAction::Kind::kRestart: SheriffRestart(&c->state); break;
      default: continue;
    }
    ++n;
    dirty_ = true;
  }
  return n;
}

bool SheriffCore::ResolveName(const std::string& name, ScriptAction::Target* target) const {
  if (name == "everything") {
    *target = ScriptAction::Target::kEverything;
    return true;
  }
  for (const SheriffCommand& c : commands_) {
    if (c.spec.id == name) {
      *target = ScriptAction::Target::kCmd;
      return true;
    }
  }
  for (const SheriffCommand& c : commands_) {
    if (GroupMatches(c.spec.group, name)) {
      *target = ScriptAction::Target::kGroup;
      return true;
    }
  }
  return false;
}

bool SheriffCore::Meets(ScriptAction::Target target, const std::string& name, WaitStatus wait) {
  for (SheriffCommand* c : Match(target, name)) {
    const std::string s = c->Status();
    const bool ok = wait == WaitStatus::kStopped ? IsStoppedStatus(s)
                                                 : (s == kStatusRunning || IsStoppedStatus(s));
    if (!ok) return false;
  }
  return true;
}

std::vector<procman_lcm::orders_t> SheriffCore::MakeOrders(int64_t now_wall_us) {
  dirty_ = false;
  std::vector<procman_lcm::orders_t> out;
  if (observer_) return out;
  for (const auto& [deputy, heard_us] : deputies_) {
    procman_lcm::orders_t o;
    o.utime = now_wall_us;
    o.deputy_id = deputy;
    o.sheriff_id = sheriff_id_;
    for (const SheriffCommand& c : commands_) {
      if (c.spec.deputy != deputy) continue;
      procman_lcm::cmd_desired_t d;
      d.cmd.command_id = c.spec.id;
      d.cmd.exec_str = c.spec.exec;
      d.cmd.group = c.spec.group;
      d.cmd.auto_respawn = c.spec.auto_respawn;
      d.cmd.stop_signal = static_cast<int8_t>(c.spec.stop_signal);
      d.cmd.stop_time_allowed = static_cast<float>(c.spec.stop_time_allowed_s);
      d.desired_runid = c.state.desired_runid;
      d.force_quit = c.state.force_quit;
      o.cmds.push_back(d);
    }
    o.ncmds = static_cast<int32_t>(o.cmds.size());
    out.push_back(std::move(o));
  }
  return out;
}

std::string DescribeAction(const ScriptAction& a) {
  std::string s;
  switch (a.kind) {
    case ScriptAction::Kind::kStart: s = "start "; break;
    case ScriptAction::Kind::kStop: s = "stop "; break;
    case ScriptAction::Kind::kRestart: s = "restart "; break;
    case ScriptAction::Kind::kWaitMs: return "wait ms " + std::to_string(a.wait_ms);
    case ScriptAction::Kind::kWaitStatus: s = "wait "; break;
    case ScriptAction::Kind::kRunScript: return "run_script \"" + a.name + "\"";
  }
  switch (a.target) {
    case ScriptAction::Target::kEverything: s += "everything"; break;
    case ScriptAction::Target::kCmd: s += "cmd \"" + a.name + "\""; break;
    case ScriptAction::Target::kGroup: s += "group \"" + a.name + "\""; break;
  }
  if (a.wait != WaitStatus::kNone) {
    s += a.kind == ScriptAction::Kind::kWaitStatus ? " status " : " wait ";
    s += a.wait == WaitStatus::kRunning ? "\"running\"" : "\"stopped\"";
  }
  return s;
}

namespace {

void Expand(const Config& config, const Script& script, std::vector<ScriptAction>* out, int depth) {
  if (depth > 64) throw ConfigError("run_script nested too deeply in \"" + script.name + "\"");
  for (const ScriptAction& a : script.actions) {
    if (a.kind == ScriptAction::Kind::kRunScript) {
      const Script* callee = config.FindScript(a.name);
      if (!callee) throw ConfigError("unknown script \"" + a.name + "\"");
      Expand(config, *callee, out, depth + 1);
    } else {
      out->push_back(a);
    }
  }
}

}  // namespace

ScriptRunner::ScriptRunner(const Config& config, const std::string& script_name)
    : name_(script_name) {
  const Script* s = config.FindScript(script_name);
  if (!s) throw ConfigError("no script \"" + script_name + "\" in the config");
  Expand(config, *s, &actions_, 0);
}

bool ScriptRunner::Step(SheriffCore* core, int64_t now_us) {
  while (pc_ < actions_.size()) {
    const ScriptAction& a = actions_[pc_];
    if (waiting_) {
      if (!core->Meets(a.target, a.name, a.wait)) return false;
      waiting_ = false;
      ++pc_;
      if (pc_ < actions_.size()) {
        wait_until_us_ = std::max(now_us, wait_until_us_ + min_gap_after_wait_us);
      }
      progress_ += "script \"" + name_ + "\": done: " + DescribeAction(a) + "\n";
      continue;
    }
    if (now_us < wait_until_us_) return false;
    progress_ += "script \"" + name_ + "\": " + DescribeAction(a) + "\n";
    switch (a.kind) {
      case ScriptAction::Kind::kStart:
      case ScriptAction::Kind::kStop:
      case ScriptAction::Kind::kRestart:
        core->Apply(a.kind, a.target, a.name);
        if (a.wait != WaitStatus::kNone) {
          waiting_ = true;
          wait_until_us_ = now_us;  // applied at; the gap counts from here
        } else {
          ++pc_;
        }
        break;
      case ScriptAction::Kind::kWaitMs:
        wait_until_us_ = now_us + static_cast<int64_t>(a.wait_ms) * 1000;
        ++pc_;
        break;
      case ScriptAction::Kind::kWaitStatus:
        waiting_ = true;
        wait_until_us_ = now_us;
        break;
      case ScriptAction::Kind::kRunScript:
        ++pc_;  // expanded by the constructor
        break;
    }
  }
  done_ = now_us >= wait_until_us_;  // a trailing "wait ms" still counts
  return done_;
}

int64_t ScriptRunner::TimeToNextUs(int64_t now_us) const {
  if (done_) return INT64_MAX / 4;
  if (waiting_) return 100000;
  return std::max<int64_t>(0, wait_until_us_ - now_us);
}

std::string ScriptRunner::TakeProgress() {
  std::string p;
  p.swap(progress_);
  return p;
}

}  // namespace evp::procman
