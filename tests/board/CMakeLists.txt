# tests for board
