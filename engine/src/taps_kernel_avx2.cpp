// The node-major engine kernel built for the avx2 instruction set (see taps_kernel.inc).
#define ANC_TAPS_KERNEL_NAME taps_block_avx2
#define ANC_TAPS_VECTOR_BYTES 32
#include "taps_kernel.inc"
