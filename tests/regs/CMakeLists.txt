# tests for regs
