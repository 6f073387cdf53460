# A project outside the tree that uses an installed vibrodem through find_package
# (tests/cli/test_consumer.sh installs the build into a temporary prefix and builds this).
cmake_minimum_required(VERSION 3.20)
project(vibrodem_consumer LANGUAGES CXX)
find_package(vibrodem 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vibrodem::core)
