# gyrosyn::service_http — the HTTP/JSON routes of `gyrosyn serve` over a JobService: its own
# event loop and HTTP/1.1 request reader (deadlines, connection cap, body limit for every
# framing), no HTTP library.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
gyrosyn_add_library(service_http service_http ${sources})
target_link_libraries(gyrosyn_service_http PUBLIC gyrosyn::service PRIVATE Threads::Threads)
