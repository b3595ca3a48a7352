# The engine-loop example as an engine builds it: against the installed package, culling only.
cmake_minimum_required(VERSION 3.25)
project(cullkit_engine_loop LANGUAGES CXX)
find_package(cullkit CONFIG REQUIRED COMPONENTS culling)
add_executable(engine_loop main.cpp)
target_compile_features(engine_loop PRIVATE cxx_std_20)
target_link_libraries(engine_loop PRIVATE cullkit::culling)
