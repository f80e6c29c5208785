/* fibtest.h -- shared helpers of the Check suites (not part of the library). */
#ifndef FIBTEST_H
#define FIBTEST_H

#include <check.h>
#include <math.h>
#include <stdlib.h>

/* |a - b| <= rtol |b| (+ a tiny absolute floor for b = 0). */
#define fib_ck_rel(a, b, rtol)                                                   \
  do {                                                                           \
    double fib_a_ = (a), fib_b_ = (b), fib_t_ = (rtol);                          \
    ck_assert_msg(fabs(fib_a_ - fib_b_) <= fib_t_ * fabs(fib_b_) + 1e-300,       \
                  "%s = %.17g, %s = %.17g, rel err %.3g > %.3g", #a, fib_a_, #b, \
                  fib_b_, fabs(fib_a_ - fib_b_) / fabs(fib_b_), fib_t_);         \
  } while (0)

/* Deterministic uniform numbers in [0, 1) for reproducible random configurations
 * (xorshift64*; tests must not depend on the platform's rand()). */
static inline double fib_test_uniform(unsigned long long *s) {
  *s ^= *s >> 12; *s ^= *s << 25; *s ^= *s >> 27;
  return (double)((*s * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

/* main() of a suite file: builds the suite, runs it with CK_ENV verbosity
 * (so CK_VERBOSITY, CK_RUN_CASE, CK_INCLUDE_TAGS / CK_EXCLUDE_TAGS apply),
 * exits non-zero on any failure. */
#define FIB_CHECK_MAIN(make_suite)                                   \
  int main(void) {                                                   \
    SRunner *sr = srunner_create(make_suite());                      \
    srunner_run_all(sr, CK_ENV);                                     \
    int nf = srunner_ntests_failed(sr);                              \
    srunner_free(sr);                                                \
    return nf ? EXIT_FAILURE : EXIT_SUCCESS;                         \
  }

#endif
