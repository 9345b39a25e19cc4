#pragma once
// Private: the simulator's renderer as an image source.

#include <memory>
#include <string>

#include "evp/camera/image_source.h"
#include "evp/camera/sources.h"

namespace evp::camera {

/// Opens a "sim" source: `options.path` is an evp-render-flight scenario file
/// (config/scenarios/*.yaml); the scripted flight is rendered frame by frame at the scenario's
/// capture fps, utime = capture.start_time_s + frame / fps (flight time). Throws SourceError if
/// the scenario cannot be loaded.
std::unique_ptr<ImageSource> OpenSimSource(const SourceOptions& options);

}  // namespace evp::camera
