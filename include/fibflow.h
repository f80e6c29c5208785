/* fibflow.h -- umbrella header of libfibflow: flexible fibers in Stokes flow.
 * See README.md and the per-module headers for units, layouts and statuses.
 * Every header declares its functions extern "C", so C++ programs include
 * them as they are. */
#ifndef FIBFLOW_H
#define FIBFLOW_H

#include "fib_version.h"
#include "fib_status.h"
#include "fib_fiber.h"
#include "fib_flow.h"
#include "fib_scene.h"
#include "fib_ini.h"
#include "fib_mobility.h"
#include "fib_isa.h"
#include "fib_ode.h"
#include "fib_diag.h"
#include "fib_run.h"
#include "fib_output.h"
#include "fib_h5.h"

#endif
