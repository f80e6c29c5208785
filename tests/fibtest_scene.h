/* fibtest_scene.h -- test helper: a validated scene from "key=value" texts. */
#ifndef FIBTEST_SCENE_H
#define FIBTEST_SCENE_H

#include <string.h>
#include "fibtest.h"
#include "fib_scene.h"
#include "fib_status.h"

/* Scene with the defaults plus the "key=value" settings of kv (NULL-terminated),
 * validated; the test fails with the library's message on any error. */
static inline fib_scene *fib_test_scene(const char *const *kv) {
  fib_scene *s = fib_scene_alloc();
  ck_assert_ptr_nonnull(s);
  char msg[256], key[64], bad[64];
  for (; *kv; kv++) {
    const char *eq = strchr(*kv, '=');
    ck_assert_ptr_nonnull(eq);
    size_t n = (size_t)(eq - *kv);
    ck_assert_uint_lt(n, sizeof key);
    memcpy(key, *kv, n);
    key[n] = 0;
    ck_assert_msg(fib_scene_set(s, key, eq + 1, msg, sizeof msg) == FIB_SUCCESS, "%s", msg);
  }
  ck_assert_msg(fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg) == FIB_SUCCESS, "%s: %s", bad, msg);
  return s;
}

#endif
