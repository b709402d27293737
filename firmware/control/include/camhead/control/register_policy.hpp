// Which registers the control socket's reg.write refuses on running cores unless forced.
#pragma once

#include "camhead/regs/regmap.hpp"

namespace camhead::control {

// Whether writing `reg` changes where or how much a core reads or writes in memory: a DMA
// address, a line stride, a buffer size, a frame geometry or a pixel format (bytes per
// pixel). Derived from the register map's own data, so a new core's registers are covered
// without a list here: the description says "bus address" (every DMA address register of
// the maps does), or a name part (array index dropped: RING_ADDR0 -> RING, ADDR) is one of
// ADDR, BASE, STRIDE, SIZE, GEOMETRY, WIDTH, HEIGHT, ACTIVE, FORMAT, or a field is WIDTH
// or HEIGHT. On hardware a wrong value lets the PL write arbitrary physical memory.
bool memoryLayoutRegister(const regs::Register& reg);

} // namespace camhead::control
