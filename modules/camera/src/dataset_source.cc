// Dataset folders: plain sorted images, KITTI, TUM and EuRoC layouts.
#include "dataset_source.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "evp/common/time.h"

namespace evp::camera {
namespace fs = std::filesystem;

namespace {

bool IsImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  static const char* kExts[] = {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"};
  return std::any_of(std::begin(kExts), std::end(kExts), [&](const char* e) { return ext == e; });
}

// "img2" < "img10": digit runs compare by value.
bool NaturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string da = a.substr(i, i2 - i), db = b.substr(j, j2 - j);
      da.erase(0, std::min(da.find_first_not_of('0'), da.size()));
      db.erase(0, std::min(db.find_first_not_of('0'), db.size()));
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

std::vector<fs::path> SortedImages(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec) && IsImageFile(e.path())) files.push_back(e.path());
  }
  if (ec) throw SourceError("cannot list " + dir.string() + ": " + ec.message());
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return NaturalLess(a.filename().string(), b.filename().string());
  });
  return files;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::ifstream OpenIndex(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw SourceError("cannot read " + p.string());
  return in;
}

[[noreturn]] void BadLine(const fs::path& file, int line, const std::string& text) {
  throw SourceError(file.string() + ":" + std::to_string(line) + ": cannot parse '" + text + "'");
}

fs::path KittiImageDir(const fs::path& dir) {
  for (const char* d : {"image_0", "image_2"}) {
    if (fs::is_directory(dir / d)) return dir / d;
  }
  return {};
}

// The folder holding data.csv and data/ of an EuRoC camera, or "".
fs::path EurocCamDir(const fs::path& dir) {
  for (const fs::path& c : {dir / "mav0" / "cam0", dir / "cam0", dir}) {
    if (fs::is_regular_file(c / "data.csv") && fs::is_directory(c / "data")) return c;
  }
  return {};
}

std::vector<DatasetEntry> ListKitti(const fs::path& dir) {
  const fs::path images = KittiImageDir(dir);
  const std::vector<fs::path> files = SortedImages(images);
  const fs::path times_file = dir / "times.txt";
  std::ifstream in = OpenIndex(times_file);
  std::vector<DatasetEntry> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t = 0;
    if (!(ss >> t) || !std::isfinite(t)) BadLine(times_file, n, line);
    if (out.size() >= files.size()) break;
    out.push_back({files[out.size()].string(), SecondsToUsRounded(t)});
  }
  if (out.size() < files.size()) {
    throw SourceError(times_file.string() + " lists " + std::to_string(out.size()) +
                      " times for " + std::to_string(files.size()) + " images in " +
                      images.string());
  }
  return out;
}

std::vector<DatasetEntry> ListTum(const fs::path& dir) {
  const fs::path index = dir / "rgb.txt";
  std::ifstream in = OpenIndex(index);
  std::vector<DatasetEntry> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t = 0;
    std::string rel;
    if (!(ss >> t >> rel) || !std::isfinite(t)) BadLine(index, n, line);
    out.push_back({(dir / rel).string(), SecondsToUsRounded(t)});
  }
  return out;
}

std::vector<DatasetEntry> ListEuroc(const fs::path& dir) {
  const fs::path cam = EurocCamDir(dir);
  const fs::path index = cam / "data.csv";
  std::ifstream in = OpenIndex(index);
  std::vector<DatasetEntry> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos) BadLine(index, n, line);
    int64_t t_ns = 0;
    try {
      std::size_t used = 0;
      t_ns = std::stoll(line.substr(0, comma), &used);
      if (used != Trim(line.substr(0, comma)).size()) BadLine(index, n, line);
    } catch (const std::logic_error&) {
      BadLine(index, n, line);
    }
    const std::string rel = Trim(line.substr(comma + 1));
    if (rel.empty()) BadLine(index, n, line);
    out.push_back({(cam / "data" / rel).string(), t_ns / 1000});
  }
  return out;
}

std::vector<DatasetEntry> ListPlain(const fs::path& dir, double fps) {
  std::vector<DatasetEntry> out;
  int64_t i = 0;
  for (const fs::path& p : SortedImages(dir)) {
    out.push_back({p.string(), SecondsToUsRounded(static_cast<double>(i++) / fps)});
  }
  return out;
}

}  // namespace

int64_t SecondsToUsRounded(double s) { return static_cast<int64_t>(std::llround(s * 1e6)); }

std::string DetectFolderLayout(const std::string& dir_str) {
  const fs::path dir(dir_str);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return "";
  if (!KittiImageDir(dir).empty() && fs::is_regular_file(dir / "times.txt")) return "kitti";
  if (fs::is_regular_file(dir / "rgb.txt")) return "tum";
  if (!EurocCamDir(dir).empty()) return "euroc";
  return "folder";
}

std::vector<DatasetEntry> ListDataset(const std::string& dir_str, const std::string& layout_in,
                                      double folder_fps) {
  const fs::path dir(dir_str);
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw SourceError("no such folder: " + dir_str);
  if (!fs::is_directory(dir, ec)) throw SourceError("not a folder: " + dir_str);
  const std::string layout = layout_in.empty() ? DetectFolderLayout(dir_str) : layout_in;
  std::vector<DatasetEntry> entries;
  if (layout == "kitti") {
    if (KittiImageDir(dir).empty()) throw SourceError(dir_str + ": no image_0/ or image_2/ (KITTI)");
    entries = ListKitti(dir);
  } else if (layout == "tum") {
    entries = ListTum(dir);
  } else if (layout == "euroc") {
    if (EurocCamDir(dir).empty()) throw SourceError(dir_str + ": no cam0/data.csv and cam0/data/ (EuRoC)");
    entries = ListEuroc(dir);
  } else if (layout == "folder") {
    if (!(folder_fps > 0)) throw SourceError("folder_fps must be > 0");
    entries = ListPlain(dir, folder_fps);
  } else {
    throw SourceError("unknown folder layout '" + layout + "'");
  }
  if (entries.empty()) throw SourceError(layout + " folder " + dir_str + " has no images");
  return entries;
}

DatasetSource::DatasetSource(std::string dir, std::string layout, std::vector<DatasetEntry> entries,
                             bool loop)
    : dir_(std::move(dir)), layout_(std::move(layout)), entries_(std::move(entries)), loop_(loop) {
  if (entries_.size() >= 2) {
    const double span_s = UsToSeconds(entries_.back().utime - entries_.front().utime);
    if (span_s > 0) nominal_fps_ = static_cast<double>(entries_.size() - 1) / span_s;
  }
  // A loop continues the time line one mean frame interval after the last image.
  const int64_t period_us = nominal_fps_ > 0 ? SecondsToUsRounded(1.0 / nominal_fps_) : 0;
  loop_span_us_ = entries_.back().utime - entries_.front().utime + period_us;
}

std::string DatasetSource::Describe() const {
  return layout_ + " folder " + dir_ + " (" + std::to_string(entries_.size()) + " images" +
         (loop_ ? ", looping)" : ")");
}

SourceStatus DatasetSource::Next(SourceFrame* frame, std::string* error) {
  if (next_ >= entries_.size()) {
    if (!loop_) return SourceStatus::kEnd;
    next_ = 0;
    ++loops_;
  }
  const std::size_t i = next_++;
  const DatasetEntry& e = entries_[i];
  std::ifstream in(e.path, std::ios::binary | std::ios::ate);
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : -1;
  if (size < 0) {
    *error = "cannot read " + e.path;
    return SourceStatus::kSkip;
  }
  buffer_.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(buffer_.data(), size)) {
    *error = "cannot read " + e.path + " (read error)";
    return SourceStatus::kSkip;
  }
  cv::Mat img;
  if (!buffer_.empty()) {
    try {
      img = cv::imdecode(cv::Mat(1, static_cast<int>(buffer_.size()), CV_8U, buffer_.data()),
                         cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      img.release();
    }
  }
  if (img.empty()) {
    *error = "cannot decode " + e.path + " (" + std::to_string(buffer_.size()) + " bytes)";
    return SourceStatus::kSkip;
  }
  if (!To8Bit(&img)) {
    *error = "unsupported pixel layout in " + e.path;
    return SourceStatus::kSkip;
  }
  frame->image = img;
  frame->utime = e.utime + loops_ * loop_span_us_;
  frame->index = static_cast<int64_t>(i);
  frame->name = e.path;
  return SourceStatus::kOk;
}

bool To8Bit(cv::Mat* img) {
  if (img->depth() == CV_16U) {
    img->convertTo(*img, CV_8U, 1.0 / 256.0);
  } else if (img->depth() != CV_8U) {
    return false;
  }
  if (img->channels() == 4) {
    cv::cvtColor(*img, *img, cv::COLOR_BGRA2BGR);
  } else if (img->channels() == 2) {
    return false;
  }
  return img->channels() == 1 || img->channels() == 3;
}

}  // namespace evp::camera
