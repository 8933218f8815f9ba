# Replays, Embree rendering, GIF/PNG output and the run report (docs/viewing.md).
find_package(GIF REQUIRED)
find_package(PNG REQUIRED)
file(GLOB FOOS_VIEW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(foos_view STATIC ${FOOS_VIEW_SOURCES})
target_include_directories(foos_view PUBLIC ${PROJECT_SOURCE_DIR})
# GIF and PNG are public: the tests decode what the library writes with the same libraries.
target_link_libraries(foos_view PUBLIC foos_engine foos_rl foos_schemas foos_options embree TBB::tbb
                      GIF::GIF PNG::PNG PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
