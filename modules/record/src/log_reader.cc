#include "evp/record/log_reader.h"

#include <sys/stat.h>

#include <cinttypes>
#include <cstring>

namespace evp::record {

namespace {

uint32_t Be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
int64_t Be64(const uint8_t* p) {
  return static_cast<int64_t>((uint64_t{Be32(p)} << 32) | uint64_t{Be32(p + 4)});
}

std::string Hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08X", v);
  return b;
}

}  // namespace

LogReader::LogReader(const std::string& path, bool resync) : path_(path), resync_(resync) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw RecordError("cannot open log " + path + ": " + std::strerror(errno));
  struct stat st {};
  if (fstat(fileno(file_), &st) != 0 || !S_ISREG(st.st_mode)) {
    std::fclose(file_);
    throw RecordError("not a regular file: " + path);
  }
  file_size_ = st.st_size;
}

LogReader::~LogReader() {
  if (file_) std::fclose(file_);
}

LogReader::HeaderCheck LogReader::ReadEventAt(int64_t offset, LogEvent* e, std::string* why) {
  uint8_t h[kHeaderBytes];
  if (fseeko(file_, offset, SEEK_SET) != 0) {
    *why = "cannot seek";
    return HeaderCheck::kBad;
  }
  const std::size_t got = std::fread(h, 1, kHeaderBytes, file_);
  if (got >= 4 && Be32(h) != kSyncWord) {
    *why = "bad sync word " + Hex32(Be32(h));
    return HeaderCheck::kBad;
  }
  if (got < static_cast<std::size_t>(kHeaderBytes)) {
    *why = "truncated event header (" + std::to_string(got) + " of 28 bytes)";
    return HeaderCheck::kTruncated;
  }
  const uint32_t channel_len = Be32(h + 20);
  const uint32_t data_len = Be32(h + 24);
  if (channel_len == 0 || channel_len > kMaxChannelLength) {
    *why = "implausible channel length " + std::to_string(channel_len);
    return HeaderCheck::kBad;
  }
  const int64_t need = int64_t{kHeaderBytes} + channel_len + data_len;
  if (offset + need > file_size_) {
    *why = "truncated event: needs " + std::to_string(need) + " bytes, " +
           std::to_string(file_size_ - offset) + " left in the file";
    return HeaderCheck::kTruncated;
  }
  e->offset = offset;
  e->event_number = Be64(h + 4);
  e->utime = Be64(h + 12);
  e->channel.resize(channel_len);
  e->data.resize(data_len);
  if (std::fread(e->channel.data(), 1, channel_len, file_) != channel_len ||
      std::fread(e->data.data(), 1, data_len, file_) != data_len) {
    *why = "read error";
    return HeaderCheck::kTruncated;
  }
  for (unsigned char c : e->channel) {
    if (c < 0x20 || c > 0x7e) {
      *why = "channel name with non-printable bytes";
      return HeaderCheck::kBad;
    }
  }
  return HeaderCheck::kOk;
}

bool LogReader::Resync(int64_t from) {
  // Scan byte by byte for a sync word that starts a complete, plausible event.
  std::vector<uint8_t> buf(1 << 16);
  int64_t base = from;
  while (base < file_size_) {
    if (fseeko(file_, base, SEEK_SET) != 0) return false;
    const std::size_t n = std::fread(buf.data(), 1, buf.size(), file_);
    if (n < 4) return false;
    for (std::size_t i = 0; i + 4 <= n; ++i) {
      if (Be32(&buf[i]) != kSyncWord) continue;
      LogEvent probe;
      std::string why;
      if (ReadEventAt(base + static_cast<int64_t>(i), &probe, &why) == HeaderCheck::kOk) {
        pos_ = base + static_cast<int64_t>(i);
        return true;
      }
    }
    base += static_cast<int64_t>(n) - 3;
  }
  return false;
}

bool LogReader::Next(LogEvent* event) {
  while (!done_) {
    if (pos_ >= file_size_) {
      done_ = true;
      return false;
    }
    std::string why;
    const HeaderCheck c = ReadEventAt(pos_, event, &why);
    if (c == HeaderCheck::kOk) {
      pos_ += kHeaderBytes + static_cast<int64_t>(event->channel.size() + event->data.size());
      ++events_;
      return true;
    }
    LogDamage d;
    d.offset = pos_;
    d.reason = why;
    if (resync_ && Resync(pos_ + 1)) {
      d.skipped_bytes = pos_ - d.offset;
      damage_.push_back(d);
      continue;
    }
    d.skipped_bytes = file_size_ - d.offset;
    damage_.push_back(d);
    done_ = true;
  }
  return false;
}

}  // namespace evp::record
