/* fib_version.h -- library version. */
#ifndef FIB_VERSION_H
#define FIB_VERSION_H

#ifdef __cplusplus
extern "C" {
#endif

#define FIB_VERSION_MAJOR 0
#define FIB_VERSION_MINOR 1
#define FIB_VERSION_PATCH 0
#define FIB_VERSION "0.1.0"

/* Version string of the library actually linked ("0.1.0"). */
const char *fib_version(void);

/* Git revision the library was built from ("unknown" outside a git tree). */
const char *fib_git_revision(void);

#ifdef __cplusplus
}
#endif

#endif
