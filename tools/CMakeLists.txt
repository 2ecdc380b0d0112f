# Command-line tools' libraries (linked into the `strata` binary).
add_subdirectory(sim)
add_subdirectory(eval)
