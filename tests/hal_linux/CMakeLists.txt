# tests for hal_linux
