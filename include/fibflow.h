/* fibflow.h -- umbrella header of libfibflow: flexible fibers in Stokes flow.
 * See README.md and the per-module headers for units, layouts and statuses. */
#ifndef FIBFLOW_H
#define FIBFLOW_H

#include "fib_version.h"
#include "fib_status.h"
#include "fib_fiber.h"
#include "fib_flow.h"
#include "fib_scene.h"
#include "fib_mobility.h"
#include "fib_isa.h"
#include "fib_ode.h"
#include "fib_diag.h"
#include "fib_run.h"
#include "fib_output.h"
#include "fib_h5.h"

#endif
