#pragma once
/// Little-endian binary encoding for EVP's own file formats (saved maps, vocabularies):
/// fixed-width integers, IEEE-754 floats, length-prefixed strings and a 64-bit FNV-1a checksum.
/// The reader checks every length against what is left, so a truncated or corrupt file is a
/// BinaryFormatError naming the byte offset, never a read past the end.

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace evp {

static_assert(sizeof(double) == 8 && sizeof(float) == 4, "IEEE-754 float and double expected");

/// A malformed byte stream: truncated, a length beyond the end, a value out of range.
class BinaryFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// 64-bit FNV-1a hash of `n` bytes (the checksum of EVP files).
inline uint64_t Fnv1a64(const char* data, std::size_t n) {
  uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<uint8_t>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

/// Appends values to a byte string, least significant byte first.
class ByteWriter {
 public:
  void U8(uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void U32(uint32_t v) { Unsigned(v, 4); }
  void U64(uint64_t v) { Unsigned(v, 8); }
  void I32(int32_t v) { Unsigned(static_cast<uint32_t>(v), 4); }
  void I64(int64_t v) { Unsigned(static_cast<uint64_t>(v), 8); }
  void F32(float v) {
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    U32(bits);
  }
  void F64(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    U64(bits);
  }
  void Bytes(const void* data, std::size_t n) { bytes_.append(static_cast<const char*>(data), n); }
  /// A u32 length, then the bytes.
  void String(const std::string& s) {
    U32(static_cast<uint32_t>(s.size()));
    bytes_.append(s);
  }
  const std::string& bytes() const { return bytes_; }
  std::string& mutable_bytes() { return bytes_; }

 private:
  void Unsigned(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  std::string bytes_;
};

/// Reads values written by ByteWriter from bytes [begin, end) of a string it does not own.
class ByteReader {
 public:
  ByteReader(const std::string& bytes, std::size_t begin, std::size_t end)
      : data_(bytes.data()), at_(begin), end_(end < bytes.size() ? end : bytes.size()) {}

  uint8_t U8() { return static_cast<uint8_t>(Unsigned(1)); }
  uint32_t U32() { return static_cast<uint32_t>(Unsigned(4)); }
  uint64_t U64() { return Unsigned(8); }
  int32_t I32() { return static_cast<int32_t>(U32()); }
  int64_t I64() { return static_cast<int64_t>(U64()); }
  float F32() {
    const uint32_t bits = U32();
    float v;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  double F64() {
    const uint64_t bits = U64();
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }
  void Bytes(void* out, std::size_t n) {
    Need(n);
    std::memcpy(out, data_ + at_, n);
    at_ += n;
  }
  std::string String(std::size_t max_size) {
    const uint32_t n = U32();
    if (n > max_size) Fail("string of " + std::to_string(n) + " bytes (at most " +
                           std::to_string(max_size) + ")");
    Need(n);
    std::string s(data_ + at_, n);
    at_ += n;
    return s;
  }
  /// A count of items of at least `min_item_bytes` each: larger than what is left is an error
  /// (guards allocations against corrupt counts).
  uint32_t Count(std::size_t min_item_bytes) {
    const uint32_t n = U32();
    if (min_item_bytes > 0 && n > remaining() / min_item_bytes) {
      Fail("count " + std::to_string(n) + " needs more bytes than the " +
           std::to_string(remaining()) + " left");
    }
    return n;
  }
  std::size_t offset() const { return at_; }
  std::size_t remaining() const { return end_ - at_; }
  bool done() const { return at_ == end_; }
  [[noreturn]] void Fail(const std::string& why) const {
    throw BinaryFormatError("byte " + std::to_string(at_) + ": " + why);
  }

 private:
  void Need(std::size_t n) const {
    if (n > end_ - at_) {
      Fail("truncated (need " + std::to_string(n) + " bytes, " + std::to_string(end_ - at_) +
           " left)");
    }
  }
  uint64_t Unsigned(int n) {
    Need(static_cast<std::size_t>(n));
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(data_[at_ + i])) << (8 * i);
    at_ += static_cast<std::size_t>(n);
    return v;
  }
  const char* data_;
  std::size_t at_;
  std::size_t end_;
};

}  // namespace evp
