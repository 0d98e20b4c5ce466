# A renderer of your own using the installed HBIG library:
#   cmake -S examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH=<hbig install prefix>
cmake_minimum_required(VERSION 3.22)
project(hbig_consumer LANGUAGES CXX)
find_package(hbig 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hbig::cpu)
