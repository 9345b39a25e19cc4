#pragma once
/// Typed ids for map entities: a KeyFrameId cannot be passed where a MapPointId is expected.

#include <cstdint>
#include <functional>
#include <ostream>

namespace evp::slam {

/// An id of entity kind `Tag`; value -1 means "none". Ids are assigned by their owner (the Map
/// for keyframes and points, the Slam instance for frames), never by a static counter.
template <class Tag>
struct Id {
  int64_t value = -1;
  constexpr Id() = default;
  constexpr explicit Id(int64_t v) : value(v) {}
  constexpr bool valid() const { return value >= 0; }
  friend constexpr bool operator==(Id a, Id b) { return a.value == b.value; }
  friend constexpr bool operator!=(Id a, Id b) { return a.value != b.value; }
  friend constexpr bool operator<(Id a, Id b) { return a.value < b.value; }
  friend constexpr bool operator>(Id a, Id b) { return a.value > b.value; }
  friend constexpr bool operator<=(Id a, Id b) { return a.value <= b.value; }
  friend constexpr bool operator>=(Id a, Id b) { return a.value >= b.value; }
  friend std::ostream& operator<<(std::ostream& os, Id id) { return os << id.value; }
};

struct FrameTag {};
struct KeyFrameTag {};
struct MapPointTag {};
using FrameId = Id<FrameTag>;
using KeyFrameId = Id<KeyFrameTag>;
using MapPointId = Id<MapPointTag>;

}  // namespace evp::slam

template <class Tag>
struct std::hash<evp::slam::Id<Tag>> {
  std::size_t operator()(evp::slam::Id<Tag> id) const noexcept {
    return std::hash<int64_t>()(id.value);
  }
};
