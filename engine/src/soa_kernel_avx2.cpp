// SPDX-License-Identifier: Apache-2.0
// The SoA engine kernel built for the avx2 instruction set (see soa_kernel.inc).
#define ANC_SOA_KERNEL_NAME soa_block_avx2
#define ANC_SOA_EXACT 1
#define ANC_SOA_VECTOR_BYTES 32
#include "soa_kernel.inc"
