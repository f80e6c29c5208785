// install_example.cpp -- a C++ program on the C library as it is (every public
// header declares extern "C"), built with g++ by tests/cli-install.sh.  Oracle:
// the unbounded rpy rung's self mobility is mu0 = 1/(6 pi eta a) = 1/3 in
// fibflow's units (doc/model.md section 3).
#include <cmath>
#include <cstdio>
#include <vector>
#include <fibflow.h>

int main() {
  char msg[512];
  int st = 0;
  fib_scene *s = fib_scene_read_ini_text("c++", "[fiber]\nN = 2\n[model]\nrung = rpy\n", &st, msg, sizeof msg);
  fib_mobility *m = s ? fib_scene_mobility(s, &st, msg, sizeof msg) : nullptr;
  if (!m) {
    std::fprintf(stderr, "%s\n", msg);
    return 2;
  }
  std::vector<double> r(6), M(36);
  fib_scene_initial_positions(s, r.data());
  bool ok = fib_mobility_assemble(m, r.data(), M.data()) == FIB_SUCCESS && std::fabs(M[0] - 1.0 / 3.0) < 1e-15;
  std::printf("fibflow %s from C++: %s\n", fib_version(), ok ? "ok" : "FAILED");
  fib_mobility_free(m);
  fib_scene_free(s);
  return ok ? 0 : 1;
}
