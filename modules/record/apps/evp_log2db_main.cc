// evp-log2db LOG DB.sqlite: an LCM log as an SQLite database.
#include <iostream>

#include "evp/record/log2db.h"

namespace {
constexpr const char* kUsage = R"(usage: evp-log2db [--with-images] [--no-resync] LOG DB.sqlite
  Reads the LCM log LOG directly and (re)creates DB.sqlite: one table per message type
  (image, pose, telemetry, mission_cmd, ...), decoded columns, indexed by utime; tables
  'channels' and 'log_info' summarise the log.
  --with-images   store image bytes in image.data (default: metadata only)
  --no-resync     stop at the first damage instead of looking for the next good event
Exit status: 0 the whole log was exported; 3 the log is damaged (everything readable was
exported, the damage is reported with its byte offset); 1 cannot read the log or write the
database; 2 bad usage.
)";
}

int main(int argc, char** argv) {
  evp::record::Log2DbOptions options;
  std::vector<std::string> paths;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--with-images") {
      options.with_images = true;
    } else if (a == "--no-resync") {
      options.resync = false;
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "evp-log2db: unknown option " << a << "\n" << kUsage;
      return 2;
    } else {
      paths.push_back(a);
    }
  }
  if (paths.size() != 2) {
    std::cerr << kUsage;
    return 2;
  }
  try {
    const evp::record::Log2DbReport report = evp::record::ExportLogToDb(paths[0], paths[1], options);
    std::cout << "evp-log2db: " << paths[0] << " -> " << paths[1] << "\n" << report.Summary() << std::flush;
    if (!report.damage.empty()) {
      std::cerr << "evp-log2db: " << paths[0] << " is damaged: exported the readable "
                << report.events << " events; first damage at byte offset "
                << report.damage.front().offset << ": " << report.damage.front().reason << "\n";
      return 3;
    }
  } catch (const std::exception& e) {
    std::cerr << "evp-log2db: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
