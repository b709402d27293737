// Decoders shared inside camhead_image.
#pragma once

#include "camhead/image/image.hpp"

namespace camhead::image {

Result<Image8> readJpeg8(const std::filesystem::path& file);
Result<ImageF> readExr(const std::filesystem::path& file);

} // namespace camhead::image
