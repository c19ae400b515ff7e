# The `anc` command-line tool: thin subcommands over the libraries.
find_package(CLI11 REQUIRED)
add_executable(anc main.cpp demo.cpp process.cpp)
target_link_libraries(anc PRIVATE anc::engine anc::io anc::options CLI11::CLI11)
