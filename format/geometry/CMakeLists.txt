# slf_geometry: the directional sphere (octant quadtrees, two maps), the positional sphere
# (subdivided polyhedra) and their report. See spec/geometry.md.
add_library(slf_geometry STATIC direction.cpp directional_sphere.cpp positional_sphere.cpp geometry_report.cpp)
target_link_libraries(slf_geometry PUBLIC slf_core glm::glm)
slf_target_defaults(slf_geometry)
