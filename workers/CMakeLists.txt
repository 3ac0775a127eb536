add_subdirectory(composite)
