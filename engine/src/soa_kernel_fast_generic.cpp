// SPDX-License-Identifier: Apache-2.0
// The fast (partial sums, FMA) SoA engine kernel built for the generic instruction set (see soa_kernel.inc).
#define ANC_SOA_KERNEL_NAME soa_block_fast_generic
#define ANC_SOA_EXACT 0
#define ANC_SOA_VECTOR_BYTES 16
#include "soa_kernel.inc"
