/* isa_variant.h -- internal: the names of one compiled variant of a kernel file
 * (lib/pair_kernels.c, lib/slit_kernels.c), which the Makefile compiles once
 * per instruction set with FIB_ISA_AVX2 or FIB_ISA_AVX512 defined (plain:
 * scalar).  ISA(name) gives the variant's symbol, ISA_NAME its word for
 * FIBFLOW_ISA and the provenance (lib/isa.c). */
#ifndef FIB_ISA_VARIANT_H
#define FIB_ISA_VARIANT_H

#if defined(FIB_ISA_AVX512)
#define ISA(name) name##_avx512
#define ISA_NAME "avx512"
#elif defined(FIB_ISA_AVX2)
#define ISA(name) name##_avx2
#define ISA_NAME "avx2"
#else
#define ISA(name) name##_scalar
#define ISA_NAME "scalar"
#endif

#endif
