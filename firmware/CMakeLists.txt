add_subdirectory(board)
add_subdirectory(platform)
add_subdirectory(pipeline)
add_subdirectory(app)
