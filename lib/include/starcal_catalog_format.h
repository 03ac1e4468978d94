/**
 * @file starcal_catalog_format.h
 * @brief Byte layout of the onboard star-catalogue blob (format version 1).
 *
 * Owned by lib/ (the reader, catalog.c) and used by the host writer (catalog_gen), so the
 * two cannot disagree. All integers and IEEE-754 doubles are little-endian; every offset
 * is in bytes from the start of the blob; no field relies on alignment (the reader
 * assembles values byte by byte, so the blob may sit at any address in flash).
 *
 * | offset | type      | field                                                        |
 * |-------:|-----------|--------------------------------------------------------------|
 * | 0      | char[8]   | magic "STARCAT1"                                             |
 * | 8      | u32       | format version (STARCAL_CATALOG_FORMAT_VERSION)              |
 * | 12     | u32       | header size (STARCAL_CATALOG_HEADER_SIZE)                    |
 * | 16     | u32       | total blob size including the trailing CRC                   |
 * | 20     | u32       | star count N (1..65535)                                      |
 * | 24     | f64       | epoch [Julian year, TT] of the star directions               |
 * | 32     | f64       | magnitude limit [Hp mag]                                     |
 * | 40     | f64       | close-pair radius used when building [rad]                   |
 * | 48     | f64       | maximum pair angle of the pair index [rad]                   |
 * | 56     | u32       | close-pair rule (STARCAL_CATALOG_RULE_*)                     |
 * | 60     | u32       | offset of the star table (N records, 32 bytes each)          |
 * | 64     | u32       | offset of the HIP order (N u16 star indices, ascending HIP)  |
 * | 68     | u32       | band count B of the sky-cell grid                            |
 * | 72     | u32       | offset of the band table (B records of u32 first_cell, u32 n_ra) |
 * | 76     | u32       | cell count C                                                 |
 * | 80     | u32       | offset of cell starts (C+1 u16: first entry of cell c)       |
 * | 84     | u32       | offset of cell members (N u16 star indices, grouped by cell) |
 * | 88     | u32       | pair count P                                                 |
 * | 92     | u32       | offset of the pair table (P records of u16 a, u16 b; a < b)  |
 * | 96     | u32       | k-vector bin count K                                         |
 * | 100    | u32       | offset of the k-vector (K+1 u32)                             |
 * | 104    | u32       | largest number of pairs in one k-vector bin                  |
 * | 108    | u8[20]    | reserved, zero                                               |
 * | 128    | ...       | sections in the order above                                  |
 * | size-4 | u32       | CRC-32 (IEEE 802.3, reflected 0xEDB88320, init and xorout 0xFFFFFFFF) of bytes [0, size-4) |
 *
 * Star record (32 bytes): f64 x, f64 y, f64 z (unit vector u_I, ICRS, at the epoch),
 * u32 HIP (of the brightest member for a merged entry), i16 magnitude [milli-mag],
 * u16 flags (STARCAL_CATALOG_STAR_*). Stars are sorted by magnitude, brightest first
 * (index 0 is the brightest), ties by HIP.
 *
 * Sky cells: B declination bands of equal height pi/B; band b covers
 * dec in [-pi/2 + b pi/B, -pi/2 + (b+1) pi/B) and is cut into n_ra equal RA cells of width
 * 2 pi/n_ra starting at RA 0. A star belongs to the cell containing its (RA, Dec) at the
 * epoch. Cell c's members are cell_members[cell_start[c] .. cell_start[c+1]).
 *
 * Pairs: every pair of stars with angular separation <= the maximum pair angle, sorted by
 * angle ascending, i.e. by the dot product d = xa*xb + ya*yb + za*zb (evaluated in that
 * order in double, no fused multiply-add) descending; ties by (a, b). k-vector: with
 * bin width w = max_pair_angle / K, kvec[k] is the number of pairs whose angle acos(d) is
 * below k w, for k = 0..K (kvec[0] = 0, kvec[K] = P). The pairs with angle in
 * [k w, (k+1) w) are pairs[kvec[k] .. kvec[k+1]).
 */
#ifndef STARCAL_CATALOG_FORMAT_H
#define STARCAL_CATALOG_FORMAT_H

/** The 8 magic bytes at offset 0. */
#define STARCAL_CATALOG_MAGIC "STARCAT1"
#define STARCAL_CATALOG_MAGIC_LEN 8u
/** Format version written and accepted. */
#define STARCAL_CATALOG_FORMAT_VERSION 1u
/** Size of the fixed header. */
#define STARCAL_CATALOG_HEADER_SIZE 128u
/** Size of the trailing CRC-32. */
#define STARCAL_CATALOG_CRC_SIZE 4u

/* Header field offsets. */
#define STARCAL_CATALOG_OFF_MAGIC 0u
#define STARCAL_CATALOG_OFF_VERSION 8u
#define STARCAL_CATALOG_OFF_HEADER_SIZE 12u
#define STARCAL_CATALOG_OFF_TOTAL_SIZE 16u
#define STARCAL_CATALOG_OFF_STAR_COUNT 20u
#define STARCAL_CATALOG_OFF_EPOCH 24u
#define STARCAL_CATALOG_OFF_MAG_LIMIT 32u
#define STARCAL_CATALOG_OFF_CLOSE_RADIUS 40u
#define STARCAL_CATALOG_OFF_MAX_PAIR_ANGLE 48u
#define STARCAL_CATALOG_OFF_CLOSE_RULE 56u
#define STARCAL_CATALOG_OFF_STARS 60u
#define STARCAL_CATALOG_OFF_HIP_ORDER 64u
#define STARCAL_CATALOG_OFF_BAND_COUNT 68u
#define STARCAL_CATALOG_OFF_BANDS 72u
#define STARCAL_CATALOG_OFF_CELL_COUNT 76u
#define STARCAL_CATALOG_OFF_CELL_START 80u
#define STARCAL_CATALOG_OFF_CELL_MEMBERS 84u
#define STARCAL_CATALOG_OFF_PAIR_COUNT 88u
#define STARCAL_CATALOG_OFF_PAIRS 92u
#define STARCAL_CATALOG_OFF_KVEC_BINS 96u
#define STARCAL_CATALOG_OFF_KVEC 100u
#define STARCAL_CATALOG_OFF_KVEC_MAX_BIN 104u
#define STARCAL_CATALOG_OFF_RESERVED 108u

/* Record sizes. */
#define STARCAL_CATALOG_STAR_SIZE 32u
#define STARCAL_CATALOG_BAND_SIZE 8u
#define STARCAL_CATALOG_PAIR_SIZE 4u

/* Offsets inside a star record. */
#define STARCAL_CATALOG_STAR_OFF_X 0u
#define STARCAL_CATALOG_STAR_OFF_Y 8u
#define STARCAL_CATALOG_STAR_OFF_Z 16u
#define STARCAL_CATALOG_STAR_OFF_HIP 24u
#define STARCAL_CATALOG_STAR_OFF_MAG 28u
#define STARCAL_CATALOG_STAR_OFF_FLAGS 30u

/** Star flag: the entry is a flux-weighted merge of stars closer than the radius. */
#define STARCAL_CATALOG_STAR_MERGED 0x0001u

/* Close-pair rule the blob was built with. */
#define STARCAL_CATALOG_RULE_KEEP 0u  /**< close pairs kept as separate stars */
#define STARCAL_CATALOG_RULE_MERGE 1u /**< merged into one flux-weighted entry (default) */
#define STARCAL_CATALOG_RULE_DROP 2u  /**< all stars of a close group removed */

/* Limits the reader enforces. */
#define STARCAL_CATALOG_MAX_STARS 65535u
#define STARCAL_CATALOG_MAX_BANDS 4096u
#define STARCAL_CATALOG_MAX_CELLS 1048576u
#define STARCAL_CATALOG_MAX_KVEC_BINS 1048576u

#endif /* STARCAL_CATALOG_FORMAT_H */
