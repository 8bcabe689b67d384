# gyrosyn::service_http — the HTTP/JSON routes of `gyrosyn serve` over a JobService: its own
# event loop and HTTP/1.1 request reader (deadlines, connection cap, body limit for every
# framing), no HTTP library; and the results page (web/), embedded as byte arrays.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB web_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*.html
     ${CMAKE_CURRENT_SOURCE_DIR}/web/*.js ${CMAKE_CURRENT_SOURCE_DIR}/web/*.css)
set(web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${web_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${web_cpp} "-DFILES=${web_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  DEPENDS ${web_files} ${CMAKE_CURRENT_SOURCE_DIR}/web/embed.cmake
  COMMENT "Embedding the results page (web/*.html, *.js, *.css)"
  VERBATIM)
gyrosyn_add_library(service_http service_http ${sources} ${web_cpp})
target_link_libraries(gyrosyn_service_http PUBLIC gyrosyn::service PRIVATE Threads::Threads)
