cmake_minimum_required(VERSION 3.13)
project(needlesteer_igtl_peer CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# Debian's libopenigtlink-dev installs /usr/lib/openigtlink/OpenIGTLinkConfig.cmake
find_package(OpenIGTLink REQUIRED)
include(${OpenIGTLink_USE_FILE})
find_package(Threads REQUIRED)

add_executable(igtl_peer igtl_peer.cxx)
target_link_libraries(igtl_peer ${OpenIGTLink_LIBRARIES} Threads::Threads)
