// This build has no libcamera: the libcamera backend is refused by the factory.
#include "camhead/capture/libcamera_source.hpp"

namespace camhead::capture {

std::unique_ptr<Source> makeLibcameraSource(const std::string&) { return nullptr; }
bool libcameraAvailable() { return false; }

} // namespace camhead::capture
