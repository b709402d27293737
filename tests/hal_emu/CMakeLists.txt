# tests for hal_emu
