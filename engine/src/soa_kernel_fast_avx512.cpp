// SPDX-License-Identifier: Apache-2.0
// The fast (partial sums, FMA) SoA engine kernel built for the avx512 instruction set (see soa_kernel.inc).
#define ANC_SOA_KERNEL_NAME soa_block_fast_avx512
#define ANC_SOA_EXACT 0
#include "soa_kernel.inc"
