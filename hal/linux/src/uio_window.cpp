// The register window of a UIO device's memory map.
#include "camhead/hal/linux/uio_window.hpp"

namespace camhead::hal::linux {

UioWindow::UioWindow(std::string name, MappedRegion region, std::uint64_t physBase)
    : MappedWindow(std::move(name), std::move(region), physBase)
{
}

} // namespace camhead::hal::linux
