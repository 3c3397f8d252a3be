#pragma once
// A folder of still images (PNG, JPG, BMP, TIFF) as a VideoSource; frames in natural sort order of the file names
// ("img2" before "img10").
#include <memory>
#include <string>
#include <vector>

#include "assets/video_source.h"

namespace twinlabel {

// Natural ("human") order of file names: digit runs compare by value, the rest case-insensitively.
bool NaturalLess(const std::string& a, const std::string& b);

// Image files of `folder` (not recursive) in natural order; error when there are none.
StatusOr<std::vector<std::string>> ListImageSequence(const std::string& folder);

// Opens an image folder; all images must have the size of the first one (checked when read).
StatusOr<std::unique_ptr<VideoSource>> OpenImageSequence(const std::string& folder,
                                                         const VideoOpenOptions& options = {});

}  // namespace twinlabel
