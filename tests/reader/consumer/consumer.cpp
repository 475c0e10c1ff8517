// The C++ API from an installed package: open, look up, print.
#include <slf/field.h>

#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  auto field = slf::Field::Open(argv[1]);
  if (!field.ok()) {
    std::fprintf(stderr, "%s\n", field.status().to_string().c_str());
    return 1;
  }
  slf::LookupCursor cursor(**field);
  auto c = (*field)->lookup(0, {0, 0, -1}, slf::Filter::kInterpolated, &cursor);
  if (!c.ok()) return 1;
  auto proxy = (*field)->proxy();
  if (!proxy.ok()) return 1;
  std::printf("C++ consumer: %llu vertices, vertex 0: %u %u %u; proxy: %s\n",
              (unsigned long long)(*field)->vertex_count(), (*c)[0], (*c)[1], (*c)[2],
              *proxy ? slf::proxy_origin_name((*proxy)->origin) : "none");
  return 0;
}
