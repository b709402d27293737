// The capture source a board file names for a camera slot.
#pragma once

#include "camhead/board/board.hpp"
#include "camhead/capture/source.hpp"
#include "camhead/capture/v4l2_io.hpp"

#include <memory>

namespace camhead::capture {

// A kernel-driven slot's source: libcamera by camera id, or V4L2 through `io`
// (the real system calls on a board, an emulated camera in tests). A slot the
// PL receives (backend fpga) has no Source: its frames come from the camrx
// driver, and asking for one is an error naming the slot.
Result<std::unique_ptr<Source>> openSource(const board::SensorSlot& slot, V4l2Io& io);

} // namespace camhead::capture
