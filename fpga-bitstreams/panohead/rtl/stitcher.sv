// stitcher: LUT-driven panorama stitcher. Walks the output panorama, reads each output
// pixel's K LUT contributions, fetches their RGB48 source texels (bilinear or nearest)
// through a block cache, normalises, applies the vignetting gain, blends with the LUT
// weights, maps to 8-bit codes (CLIP, REINHARD or LOG tone map and the sRGB ROM) and writes
// the framebuffer.
// Registers: ip/stitcher.json (bank panohead_stitcher_regs generated from it); arithmetic
// bit-exact with the golden model hal/emu/src/stitcher_model.cpp (tests/rtl checks frames
// byte for byte). One clock (aclk) for registers and DDR.
//
// Frame sequence on CTRL.START (the main FSM takes one contribution at a time; a second FSM,
// the output stage of 5., tone-maps, codes and packs each pixel while the main FSM fetches and
// accumulates the next one, S_VAL handing over when it is free):
//  1. LUT header: the first 48 bytes at LUT_ADDR (a 6-beat burst). LUT_SIZE < 128, or a
//     LUT address the 32-bit read master cannot reach (LUT_ADDR_HI != 0, LUT_ADDR_LO not
//     8-byte aligned) or a read answered with an error: DDR_READ. Magic/version: LUT_FORMAT.
//     header_bytes < 128, header_bytes + entry_bytes != LUT_SIZE, entry_bytes != W*H*K*8:
//     LUT_SIZE; also header_bytes not a multiple of 8 (the format rounds it to 64; the
//     model would accept it, this core reads whole 8-byte words).
//  2. CRC pass: a separate pass over the entry bytes (INCR bursts of <= 16 beats, never
//     across 4 KiB) computes CRC32 (reflected 0xEDB88320) into LUT_CRC_COMPUTED before any
//     pixel is written; a mismatch clears STATUS.LUT_VALID and stops with LUT_CRC, so as in
//     the model no pixel is written from a corrupt LUT. (The LUT is read twice per frame;
//     PERF_DDR_RD_BYTES counts it once, as the model does, see 6.)
//  3. The model's checks in its order: K (header vs LUT_K, 1..MAX_K) LUT_FORMAT; W/H vs
//     OUT_WIDTH/OUT_HEIGHT BAD_GEOMETRY; OUT_FORMAT not RGB888/XRGB8888/MONO8 BAD_GEOMETRY;
//     framebuffer (stride < W*bpp, stride or address not a multiple of 64) DDR_WRITE;
//     tone-map operator > LOG LUT_FORMAT; source geometry/levels BAD_GEOMETRY; HDR weight
//     mode > FLAT LUT_FORMAT. Then what this core does not implement stops the frame with
//     BAD_GEOMETRY (the model's code for configurations it does not model) instead of
//     writing wrong pixels: OUT_WIDTH above MAX_OUT_WIDTH (the line buffer), MB_CTRL.ENABLE
//     (multi-band blending, model only so far).
//  4. Per output pixel and slot: camera 63 is empty; a camera >= min(camera_count, 8) is
//     skipped and the frame ends with CAM_INDEX after every pixel is written (as the model).
//     Texels: nearest ((x + 8) >> 4) or the four bilinear taps with 4-bit weights (taps of
//     weight 0 are not fetched), clamped to the source, at CAM_BASEn + y*CAM_STRIDE + x*6.
//     s = (sum + 128) >> 8; r = max(s - BLACK, 0) * 2^16 / FS (FS = 2^BITS - 1 - BLACK, an
//     exact division: reciprocal floor(2^48 / FS) computed once per frame, one correction);
//     r = r * gain >> 8; acc += r * weight; value = acc >> 14; r = value * TONEMAP_SCALE
//     (mod 2^64) >> 16, at most 2^40; t = min(r, 65535) or, with TONEMAP_ENABLE (CLIP),
//     min((r << 16) / TONEMAP_WHITE, 65535) (a 16-step divider, saturation tested first),
//     or REINHARD: x = min(r, 2^24), num = x (2^16 + min((x << 16) / W2, 2^24)) >> 16,
//     t = min((num << 16) / (2^16 + x), 65535), W2 = max(W^2 >> 16, 1) (two 64-step dividers),
//     or LOG: t = min((L(2^16 + r) << 16) / LW, 65535), LW = max(L(2^16 + TONEMAP_WHITE), 1)
//     computed once per frame (during the 2^48 / FS reciprocal, no extra cycles), with
//     L(v) = log2 of a u16.16 v >= 1 as u5.16: exponent = leading one - 16 (a leading-one
//     detector over 41 bits), the 26 bits below the leading one split into i (10) and f (16),
//     mantissa ROM[i] + ((ROM[i+1] - ROM[i]) f >> 16) (stitcher_log2_rom.sv, 1025 entries
//     log2(1 + i/1024) u0.16; equal to the model's (ROM[i] (2^16 - f) + ROM[i+1] f) >> 16).
//     The ROM's read is registered. One datapath for the three channels, 3 cycles each
//     (normalize and address ROM[i], ROM[i+1], interpolate), then the CLIP divider (16 steps,
//     saturation tested first) with LW as divisor: LOG costs 9 cycles per pixel more than CLIP;
//     code = GAMMA_ROM[t >> 4] (stitcher_gamma_rom.sv) or (t * 255 + 32767) / 65535.
//     HDR (CTRL.HDR_ENABLE), per channel: E = min(f^-1(z) * HDR_INV_EXPOSUREn >> 24
//     (saturating), 2^32 - 1) * gain >> 8 with f^-1 the RESPONSE_DATA table or the linear
//     path (min(z, 2^BITS - 1) - BLACK)+ * 2^24 / FS; w = weight * h(z) (HAT, SAT, FLAT u1.8
//     from the same reciprocal, 0 at or above HDR_CLIP.HIGH); r = sum E w / sum w (a 64-step
//     divider per channel) or sum E weight >> 14 when every w is 0. Three channels one after
//     another through the response table's single read port.
//     Adaptive Gaussian range term (lut-format.md, "Adaptive Gaussian range term"): with
//     BLEND GAUSSIAN, no HDR, header sigma_r S > 0 and K <= 4, RECIP = (2^32 + S/2) / S once
//     per frame (a 33-step divider after the FS reciprocal); a pixel whose slot 0 has bit 38
//     holds each fetched contribution's r (3 x 34 bits) and LUT weight instead of
//     accumulating, then per contribution Y = (R + 2G + B) >> 2, d = |Y - Y_0| (Y_0: the
//     first fetched), i = min(((d RECIP mod 2^64) + 2^26) >> 27, 255) (mod 2^64 as the
//     model's uint64), c = weight * RANGE[i] (stitcher_range_rom.sv), N = sum c;
//     w_k = (c_k << 14) / N for k >= 1 (one 15-step divider, one contribution after the
//     other), w_0 = 16384 - sum w_k; N = 0 (slot 0's weight 0 and every c 0) keeps the LUT
//     weights. acc += r_k w_k through the same three multipliers as the plain path.
//     Statistics of every contribution as the model (HDR_STAT_*): covered, all saturated,
//     all at the noise floor, min/max of the green radiance (linear path or the
//     RESPONSE_DATA table, times HDR_INV_EXPOSUREn).
//  5. Output: RGB888, XRGB8888 (B G R 0xff), MONO8 ((54 R + 183 G + 19 B + 128) >> 8)
//     assembled into a line buffer, each line written through the AXI4 write master at
//     OUT_ADDR[OUT_INDEX.NEXT] + v * OUT_STRIDE in INCR bursts (<= 16 beats, never across
//     4 KiB), the line's last beat with partial WSTRB. A write response not OKAY: DDR_WRITE
//     at the frame's end (the model checks the buffer is memory before the frame).
//  6. Done: OUT_INDEX.NEXT toggles with AUTO_FLIP; PERF_FRAMES += 1; PERF_CYCLES are the
//     real aclk cycles from start to done (the model writes an estimate, W*H + header/8);
//     PERF_DDR_RD_BYTES as the model counts it (LUT_SIZE + 24 bytes per bilinear or 6 per
//     nearest contribution, saturating), not the bus traffic (the CRC pass and the cache
//     change that); PERF_DDR_WR_BYTES = W*H*bpp.
//
// Read master: up to 8 bursts in flight (one ID, answered in order), fed by three requesters
// in priority order: the pixel loop's cache miss, the LUT ring (32 words, refilled in bursts
// of <= 16 while there is room, so the LUT entries and the CRC pass stream ahead of their
// use) and the prefetcher, which decodes the LUT entries up to 4 words ahead of the pixel
// loop and requests the source lines their taps will read (only those: a tap of weight 0 is
// not prefetched either).
// Source cache: direct-mapped, 2^CACHE_INDEX_BITS lines of 64 bytes (one 8-beat burst,
// 64-byte aligned), tagged by bus address, a line valid or pending (requested, in flight),
// invalidated at every start (the sources change every frame), in two banks by word parity
// so that one lookup reads a tap's two words (a second lookup when they span two lines).
// Hits and misses (one per lookup of the pixel loop: a line still in flight is a miss) on
// dbg_cache_hits/misses: the register map has no counters for them. A line the prefetcher
// replaces while the pixel loop still wants it is fetched again (the source ratio of the
// throughput table counts it).
//
// Throughput (build/tests/rtl/test_rtl_stitcher "RTL stitcher: throughput*", ring8 LUTs, 64x32,
// ZCU104 DDR preset; README "Stitcher throughput per DDR preset"): 21.2 / 32.8 / 46.6 cycles
// per output pixel at K = 1 / 2 / 4 (the sequential FSM with one burst in flight took 90.9 /
// 153.6 / 224.1), source ratio <= 1.04. Per fetched contribution ~14 cycles of states (DEC,
// TEX, a tap in S_CW + S_TACC, NORM1, NORM2, HA, HB, RAD, SLOT); the 64-bit read port then
// runs at 59-79 % of its 8 B a cycle, the next bound.
//
// OUT_INDEX and RESPONSE_INDEX are written by the core too (the flip, the auto-increment)
// and the generated bank has no hardware write for rw registers: the core keeps both and
// substitutes them in the AXI4-Lite read data of their offsets (from stitcher_defs.svh).
// SOFT_RESET returns the registers and the core's state to reset; a read burst in flight
// is completed (its data dropped) before the next start. Known gap: a SOFT_RESET while a
// framebuffer burst is being written drops AWVALID/WVALID mid-burst (an AXI violation that
// can leave the write port waiting); only SOFT_RESET in idle is tested.
`include "camhead_axi_lite.svh"
module stitcher #(
    parameter int unsigned MAX_K = 4,               // capability max_contributions
    parameter int unsigned MAX_OUT_WIDTH = 4096,    // capability max_out_width (line buffer)
    parameter int unsigned CACHE_INDEX_BITS = 8,    // source cache lines: 2^bits x 64 bytes
    parameter bit          PREFETCH = 1'b1          // 0: no source-line prefetcher (fewer LUTs, slower)
) (
    input  logic        aclk,
    input  logic        aresetn,
    `CAMHEAD_AXIL_SLAVE_PORTS(16),
    // AXI4 read master (LUT and sources), 64-bit data
    output logic [31:0] m_axi_araddr,
    output logic [7:0]  m_axi_arlen,
    output logic [2:0]  m_axi_arsize,
    output logic [1:0]  m_axi_arburst,
    output logic        m_axi_arvalid,
    input  logic        m_axi_arready,
    input  logic [63:0] m_axi_rdata,
    input  logic [1:0]  m_axi_rresp,
    input  logic        m_axi_rlast,
    input  logic        m_axi_rvalid,
    output logic        m_axi_rready,
    // AXI4 write master (framebuffer)
    output logic [31:0] m_axi_awaddr,
    output logic [7:0]  m_axi_awlen,
    output logic [2:0]  m_axi_awsize,
    output logic [1:0]  m_axi_awburst,
    output logic        m_axi_awvalid,
    input  logic        m_axi_awready,
    output logic [63:0] m_axi_wdata,
    output logic [7:0]  m_axi_wstrb,
    output logic        m_axi_wlast,
    output logic        m_axi_wvalid,
    input  logic        m_axi_wready,
    input  logic [1:0]  m_axi_bresp,
    input  logic        m_axi_bvalid,
    output logic        m_axi_bready,
    output logic        irq,
    output logic [31:0] dbg_cache_hits,
    output logic [31:0] dbg_cache_misses,
    output logic [15:0] dbg_state          // FSM state, for a test's timeout message
);
`include "stitcher_defs.svh"

    localparam int unsigned CIB = CACHE_INDEX_BITS;
    localparam int unsigned LINE_WORDS = MAX_OUT_WIDTH * 4 / 8;
    localparam int unsigned LWB = $clog2(LINE_WORDS);
    localparam logic [31:0] LUT_MAGIC = 32'h54554C43;  // lut-header.json "magic"

    // ---------------------------------------------------------------- register bank
    logic [31:0] ctrl_q, irq_status_q, irq_enable_q, lut_lo_q, lut_hi_q, lut_size_q, lut_crc_q;
    logic [31:0] lut_k_q, cam_base_q [8], cam_stride_q, cam_size_q, levels_q, out_w_q, out_h_q;
    logic [31:0] out_addr_q [2], out_stride_q, out_index_q, out_format_q, hdr_ctrl_q, hdr_clip_q;
    logic [31:0] inv_exp_q [8], resp_index_q, resp_data_q, tm_ctrl_q, tm_scale_q, tm_white_q, mb_ctrl_q;
    logic        ctrl_wr, out_index_wr, resp_index_wr, resp_data_wr;
    logic [37:0] wr_unused;
    logic [31:0] status_r, err_code_r, irq_set, crc_computed_r;
    logic [31:0] perf_cycles_r, perf_rd_r, perf_wr_r, perf_frames_r;
    logic [31:0] stat_covered_r, stat_high_r, stat_low_r, stat_rmin_r, stat_rmax_r;
    logic [31:0] bank_rdata;
    logic        soft_reset;

    panohead_stitcher_regs regs (
        .aclk, .aresetn, .sw_reset(soft_reset),
        .CTRL_q(ctrl_q), .CTRL_wr(ctrl_wr), .STATUS_i(status_r), .ERR_CODE_i(err_code_r),
        .IRQ_STATUS_set(irq_set), .IRQ_STATUS_q(irq_status_q), .IRQ_STATUS_wr(wr_unused[0]),
        .IRQ_ENABLE_q(irq_enable_q), .IRQ_ENABLE_wr(wr_unused[1]),
        .LUT_ADDR_LO_q(lut_lo_q), .LUT_ADDR_LO_wr(wr_unused[2]),
        .LUT_ADDR_HI_q(lut_hi_q), .LUT_ADDR_HI_wr(wr_unused[3]),
        .LUT_SIZE_q(lut_size_q), .LUT_SIZE_wr(wr_unused[4]),
        .LUT_CRC_EXPECTED_q(lut_crc_q), .LUT_CRC_EXPECTED_wr(wr_unused[5]),
        .LUT_CRC_COMPUTED_i(crc_computed_r),
        .LUT_K_q(lut_k_q), .LUT_K_wr(wr_unused[6]),
        .CAM_BASE0_q(cam_base_q[0]), .CAM_BASE0_wr(wr_unused[7]),
        .CAM_BASE1_q(cam_base_q[1]), .CAM_BASE1_wr(wr_unused[8]),
        .CAM_BASE2_q(cam_base_q[2]), .CAM_BASE2_wr(wr_unused[9]),
        .CAM_BASE3_q(cam_base_q[3]), .CAM_BASE3_wr(wr_unused[10]),
        .CAM_BASE4_q(cam_base_q[4]), .CAM_BASE4_wr(wr_unused[11]),
        .CAM_BASE5_q(cam_base_q[5]), .CAM_BASE5_wr(wr_unused[12]),
        .CAM_BASE6_q(cam_base_q[6]), .CAM_BASE6_wr(wr_unused[13]),
        .CAM_BASE7_q(cam_base_q[7]), .CAM_BASE7_wr(wr_unused[14]),
        .CAM_STRIDE_q(cam_stride_q), .CAM_STRIDE_wr(wr_unused[15]),
        .CAM_SIZE_q(cam_size_q), .CAM_SIZE_wr(wr_unused[16]),
        .SOURCE_LEVELS_q(levels_q), .SOURCE_LEVELS_wr(wr_unused[17]),
        .OUT_WIDTH_q(out_w_q), .OUT_WIDTH_wr(wr_unused[18]),
        .OUT_HEIGHT_q(out_h_q), .OUT_HEIGHT_wr(wr_unused[19]),
        .OUT_ADDR0_q(out_addr_q[0]), .OUT_ADDR0_wr(wr_unused[20]),
        .OUT_ADDR1_q(out_addr_q[1]), .OUT_ADDR1_wr(wr_unused[21]),
        .OUT_STRIDE_q(out_stride_q), .OUT_STRIDE_wr(wr_unused[22]),
        .OUT_INDEX_q(out_index_q), .OUT_INDEX_wr(out_index_wr),
        .OUT_FORMAT_q(out_format_q), .OUT_FORMAT_wr(wr_unused[23]),
        .HDR_CTRL_q(hdr_ctrl_q), .HDR_CTRL_wr(wr_unused[24]),
        .HDR_CLIP_q(hdr_clip_q), .HDR_CLIP_wr(wr_unused[25]),
        .MB_CTRL_q(mb_ctrl_q), .MB_CTRL_wr(wr_unused[37]),
        .HDR_INV_EXPOSURE0_q(inv_exp_q[0]), .HDR_INV_EXPOSURE0_wr(wr_unused[26]),
        .HDR_INV_EXPOSURE1_q(inv_exp_q[1]), .HDR_INV_EXPOSURE1_wr(wr_unused[27]),
        .HDR_INV_EXPOSURE2_q(inv_exp_q[2]), .HDR_INV_EXPOSURE2_wr(wr_unused[28]),
        .HDR_INV_EXPOSURE3_q(inv_exp_q[3]), .HDR_INV_EXPOSURE3_wr(wr_unused[29]),
        .HDR_INV_EXPOSURE4_q(inv_exp_q[4]), .HDR_INV_EXPOSURE4_wr(wr_unused[30]),
        .HDR_INV_EXPOSURE5_q(inv_exp_q[5]), .HDR_INV_EXPOSURE5_wr(wr_unused[31]),
        .HDR_INV_EXPOSURE6_q(inv_exp_q[6]), .HDR_INV_EXPOSURE6_wr(wr_unused[32]),
        .HDR_INV_EXPOSURE7_q(inv_exp_q[7]), .HDR_INV_EXPOSURE7_wr(wr_unused[33]),
        .RESPONSE_INDEX_q(resp_index_q), .RESPONSE_INDEX_wr(resp_index_wr),
        .RESPONSE_DATA_q(resp_data_q), .RESPONSE_DATA_wr(resp_data_wr),
        .TONEMAP_CTRL_q(tm_ctrl_q), .TONEMAP_CTRL_wr(wr_unused[34]),
        .TONEMAP_SCALE_q(tm_scale_q), .TONEMAP_SCALE_wr(wr_unused[35]),
        .TONEMAP_WHITE_q(tm_white_q), .TONEMAP_WHITE_wr(wr_unused[36]),
        .PERF_CYCLES_i(perf_cycles_r), .PERF_DDR_RD_BYTES_i(perf_rd_r),
        .PERF_DDR_WR_BYTES_i(perf_wr_r), .PERF_FRAMES_i(perf_frames_r),
        .HDR_STAT_COVERED_i(stat_covered_r), .HDR_STAT_CLIP_HIGH_i(stat_high_r),
        .HDR_STAT_CLIP_LOW_i(stat_low_r), .HDR_STAT_RAD_MIN_i(stat_rmin_r),
        .HDR_STAT_RAD_MAX_i(stat_rmax_r),
        .s_axi_awaddr, .s_axi_awvalid, .s_axi_awready, .s_axi_wdata, .s_axi_wstrb,
        .s_axi_wvalid, .s_axi_wready, .s_axi_bresp, .s_axi_bvalid, .s_axi_bready,
        .s_axi_araddr, .s_axi_arvalid, .s_axi_arready, .s_axi_rdata(bank_rdata),
        .s_axi_rresp, .s_axi_rvalid, .s_axi_rready);

    assign soft_reset = ctrl_wr && ctrl_q[CTRL_SOFT_RESET_LSB];
    logic start;
    assign start = ctrl_wr && ctrl_q[CTRL_START_LSB] && !ctrl_q[CTRL_SOFT_RESET_LSB];

    // OUT_INDEX and RESPONSE_INDEX as the core holds them, in the read data of their offsets.
    logic [1:0]  out_index_r;
    logic [11:0] resp_index_r;
    logic [1:0]  rd_sub;   // 1: OUT_INDEX, 2: RESPONSE_INDEX read in flight
    always_ff @(posedge aclk) begin
        if (!aresetn) rd_sub <= 2'd0;
        else if (s_axi_arvalid && s_axi_arready)
            rd_sub <= {s_axi_araddr == RESPONSE_INDEX_OFFSET[15:0], s_axi_araddr == OUT_INDEX_OFFSET[15:0]};
    end
    assign s_axi_rdata = rd_sub[0] ? {30'd0, out_index_r}
                       : rd_sub[1] ? {20'd0, resp_index_r} : bank_rdata;

    // Inverse response table (RESPONSE_DATA, u8.24), one entry per 12-bit code.
    logic [31:0] response_mem [4096];
    logic [31:0] response_q;
    logic [11:0] response_raddr;
    always_ff @(posedge aclk) begin
        if (resp_data_wr) response_mem[resp_index_r] <= resp_data_q;
        response_q <= response_mem[response_raddr];
    end

    // ---------------------------------------------------------------- AXI4 read engine
    // Up to RD_SLOTS bursts in flight, answered in order (one ID): a FIFO keeps each accepted
    // burst's destination (0: the LUT ring, 1: cache line rf_idx) and its last beat. At most
    // one request a cycle, by priority: the pixel loop's cache miss (dm_go), the LUT ring's
    // next burst (lut_go), the prefetcher's source line (pf_go). The read port answers
    // whatever it was asked for; the bus never waits on the datapath (RREADY is high while a
    // burst is in flight: the ring and the cache always have the room requested).
    localparam int unsigned RD_SLOTS = 8;
    localparam int unsigned TAGW = 26 - CIB;
    logic [3:0]     rf_wr, rf_rd;          // FIFO pointers, count rf_wr - rf_rd
    logic           rf_dest [RD_SLOTS];
    logic [CIB-1:0] rf_idx [RD_SLOTS];
    logic [3:0]     rf_last [RD_SLOTS];    // beats - 1
    logic [3:0]     rd_beat;
    logic           rd_err;                // sticky within a frame
    logic           rd_err_clear;
    logic           rd_quiet, beat_in, beat_last, head_dest, fill_done;
    logic [CIB-1:0] head_idx;
    assign rd_quiet = rf_wr == rf_rd;
    assign head_dest = rf_dest[rf_rd[2:0]];
    assign head_idx = rf_idx[rf_rd[2:0]];
    assign beat_in = m_axi_rvalid && !rd_quiet;
    assign beat_last = beat_in && (m_axi_rlast || rd_beat == rf_last[rf_rd[2:0]]);
    assign fill_done = beat_last && head_dest;
    assign m_axi_arsize = 3'd3;
    assign m_axi_awsize = 3'd3;
    assign m_axi_awburst = 2'b01;
    assign m_axi_bready = 1'b1;
    assign m_axi_arburst = 2'b01;
    assign m_axi_rready = !rd_quiet;
    // the requests of this cycle (set below) and the one granted
    logic           req_free, dm_req, pf_req, lut_req, dm_go, pf_go, lut_go;
    logic [31:0]    req_addr;
    logic [4:0]     req_beats;
    logic [CIB-1:0] req_idx;
    assign req_free = !m_axi_arvalid && 4'(rf_wr - rf_rd) < 4'(RD_SLOTS);
    assign dm_go = req_free && dm_req;
    assign lut_go = req_free && !dm_req && lut_req;
    assign pf_go = req_free && !dm_req && !lut_req && pf_req;
    always_ff @(posedge aclk) begin
        if (!aresetn) begin
            m_axi_arvalid <= 1'b0;
            m_axi_araddr <= 32'd0;
            m_axi_arlen <= 8'd0;
            rf_wr <= 4'd0;
            rf_rd <= 4'd0;
            rd_beat <= 4'd0;
            rd_err <= 1'b0;
        end else begin
            if (rd_err_clear) rd_err <= 1'b0;
            if (m_axi_arvalid && m_axi_arready) m_axi_arvalid <= 1'b0;
            if (dm_go || lut_go || pf_go) begin
                m_axi_arvalid <= 1'b1;
                m_axi_araddr <= req_addr;
                m_axi_arlen <= {4'd0, 4'(req_beats - 5'd1)};
                rf_dest[rf_wr[2:0]] <= !lut_go;
                rf_idx[rf_wr[2:0]] <= req_idx;
                rf_last[rf_wr[2:0]] <= 4'(req_beats - 5'd1);
                rf_wr <= rf_wr + 4'd1;
            end
            if (beat_in) begin
                if (m_axi_rresp != 2'b00) rd_err <= 1'b1;
                rd_beat <= beat_last ? 4'd0 : rd_beat + 4'd1;
                if (beat_last) rf_rd <= rf_rd + 4'd1;
            end
        end
    end

    // LUT ring: 32 words, written in order by the LUT bursts (lwr), consumed in order (lrd);
    // a burst is requested while the words buffered, in flight and asked for fit.
    logic [63:0] lbuf [32];
    logic [5:0]  lwr, lrd, lut_flight;
    always_ff @(posedge aclk)
        if (beat_in && !head_dest) lbuf[lwr[4:0]] <= m_axi_rdata;

    // Source cache
    localparam int unsigned CLINES = 1 << CIB;
    // two banks by word parity (word j of a line in bank j[0], row j >> 1), so a lookup reads
    // words j and j + 1 of a line at once (j = 7: only j, j + 1 is in the next line)
    logic [63:0] cache_b0 [CLINES * 4], cache_b1 [CLINES * 4];
    logic [63:0] cb0_q, cb1_q, clo, chi;
    logic [CIB+1:0] cb0_raddr, cb1_raddr;
    logic [TAGW-1:0] tags [CLINES];
    logic [CLINES-1:0] valid, pending;     // pending: requested, its fill in flight
    always_ff @(posedge aclk) begin
        if (beat_in && head_dest && !rd_beat[0]) cache_b0[{head_idx, rd_beat[2:1]}] <= m_axi_rdata;
        if (beat_in && head_dest && rd_beat[0]) cache_b1[{head_idx, rd_beat[2:1]}] <= m_axi_rdata;
        cb0_q <= cache_b0[cb0_raddr];
        cb1_q <= cache_b1[cb1_raddr];
    end

    // Line buffer of the output line
    logic [63:0] line_mem [LINE_WORDS];
    logic [63:0] line_q;
    logic [LWB-1:0] line_waddr, line_raddr;
    logic [63:0] line_wdata;
    logic        line_we;
    always_ff @(posedge aclk) begin
        if (line_we) line_mem[line_waddr] <= line_wdata;
        line_q <= line_mem[line_raddr];
    end

    // Gamma ROMs, one per channel
    logic [15:0] tval [3];
    logic [7:0]  gcode [3];
    stitcher_gamma_rom gamma_r (.t(tval[0][15:4]), .code(gcode[0]));
    stitcher_gamma_rom gamma_g (.t(tval[1][15:4]), .code(gcode[1]));
    stitcher_gamma_rom gamma_b (.t(tval[2][15:4]), .code(gcode[2]));

    function automatic logic [31:0] crc_word(input logic [31:0] c, input logic [63:0] w);
        logic [31:0] r;
        r = c;
        for (int i = 0; i < 64; i++) begin
            r = ((r[0] ^ w[i]) != 1'b0) ? ((r >> 1) ^ 32'hEDB88320) : (r >> 1);
        end
        crc_word = r;
    endfunction

    // A LUT entry's source position: {fx, fy, tx0, tx1, ty0, ty1}, the texel of tap 0 and the
    // clamped neighbour (min(x0 + 1, W - 1), min(x0, W - 1), widths of the source up to 2^13).
    function automatic logic [59:0] tap_origin(input logic [31:0] xy, input logic bil, input logic [31:0] size);
        logic [12:0] x0, y0, wm1, hm1, x1c, y1c, x0c, y0c;
        logic [3:0] fxo, fyo;
        wm1 = 13'(size[15:0] - 16'd1);
        hm1 = 13'(size[31:16] - 16'd1);
        if (bil) begin
            x0 = {1'b0, xy[15:4]};
            y0 = {1'b0, xy[31:20]};
            fxo = xy[3:0];
            fyo = xy[19:16];
        end else begin
            x0 = 13'((17'(xy[15:0]) + 17'd8) >> 4);
            y0 = 13'((17'(xy[31:16]) + 17'd8) >> 4);
            fxo = 4'd0;
            fyo = 4'd0;
        end
        x1c = ({3'd0, x0} + 16'd1 < size[15:0]) ? x0 + 13'd1 : wm1;
        y1c = ({3'd0, y0} + 16'd1 < size[31:16]) ? y0 + 13'd1 : hm1;
        x0c = ({3'd0, x0} < size[15:0]) ? x0 : wm1;
        y0c = ({3'd0, y0} < size[31:16]) ? y0 : hm1;
        tap_origin = {fxo, fyo, x0c, x1c, y0c, y1c};
    endfunction

    // One step of the tone map's division: {remainder, quotient} with the next quotient bit
    // shifted in (the remainder doubled, less the divisor d where it fits; the remainder's
    // bit 32 and the quotient's top bit shift out).
    /* verilator lint_off UNUSEDSIGNAL */
    function automatic logic [48:0] clip_step(input logic [48:0] rq, input logic [31:0] d);
        logic [32:0] r2;
        r2 = {rq[47:16], 1'b0};
        clip_step = r2 >= {1'b0, d} ? {r2 - {1'b0, d}, rq[14:0], 1'b1} : {r2, rq[14:0], 1'b0};
    endfunction
    /* verilator lint_on UNUSEDSIGNAL */

    // One step of a restoring division: {quotient bit, remainder} of a partial remainder r
    // against the divisor d (both up to 50 bits; the dividers below zero-extend theirs).
    function automatic logic [50:0] div_step(input logic [49:0] r, input logic [49:0] d);
        div_step = r >= d ? {1'b1, r - d} : {1'b0, r};
    endfunction

    // ---------------------------------------------------------------- main FSM
    typedef enum logic [5:0] {
        S_IDLE, S_HDR, S_HCHK, S_HSIZE, S_CRC, S_CRCDONE, S_CHECK, S_RECIP,
        S_PIX, S_ENT, S_DEC, S_TEX, S_W1, S_TACC, S_NORM1, S_NORM2, S_RAD, S_SLOT,
        S_VAL, S_FLUSH, S_WL_AW, S_WL_RD, S_WL_W, S_LINE,
        S_DRAIN, S_FIN, S_FAIL, S_LW, S_CW, S_WL_RD2, S_HA, S_HB, S_HDIV,
        S_SRECIP, S_RG, S_RG2, S_RGD, S_RGQ, S_RGA, S_RGF
    } state_t;
    // the output stage, one pixel behind the main FSM (O_IDLE: free for the next)
    typedef enum logic [2:0] {O_IDLE, O_TM, O_DIV, O_GAM, O_PACK, O_RDIV, O_LOG} ostate_t;
    ostate_t ostate;
    state_t state, lw_ret;
    logic        tw2;                  // the tap's second word in the next line (a second lookup)

    // LUT stream: next word address, words left
    logic [31:0] lut_ptr, lut_left;
    logic [63:0] lw_word;
    logic [63:0] ent;                  // the LUT ring's next word
    assign ent = lbuf[lrd[4:0]];
    // cache word request
    logic [31:0] cw_addr;
    logic        cw_filled;
    // header
    logic [63:0] hw [6];
    logic [2:0]  hcount;
    logic [15:0] header_bytes;
    logic [31:0] lut_w, lut_h, entry_bytes;
    logic [7:0]  lut_kk, lut_cams;
    logic [15:0] sigma_r;
    logic [63:0] wh_prod;
    logic [31:0] crc, crc_left;
    // frame constants
    logic [2:0]  bpp;
    logic        bilinear, tonemap, gamma, fb_sel;
    logic [31:0] fb_addr;
    logic [16:0] full_scale;          // 2^BITS - 1 - BLACK (> 0 once checked)
    logic [11:0] black;
    logic [12:0] white_code;
    logic [48:0] recip;               // floor(2^48 / full_scale)
    logic [49:0] div_rem;
    logic [5:0]  div_n;
    // pixel loop
    logic [31:0] pu, pv;
    logic [2:0]  slot;
    logic [63:0] acc [3];
    logic        any, all_sat, all_low, bad_index;
    logic [2:0]  camc;
    logic [14:0] weight;
    logic [9:0]  gain;
    logic [12:0] tx0, ty0, tx1, ty1;
    logic [3:0]  fx, fy;
    logic [1:0]  tex;
    logic [2:0]  tex_off;            // the tap's byte offset in its first word
    logic [63:0] w0;
    logic [26:0] tsum [3];
    logic [16:0] sval [3];            // s (unclamped, up to 65535)
    logic [31:0] qest [3];
    logic [35:0] qg_est;              // green inverse, linear path
    logic [11:0] codes [3];           // min(s, 4095) per channel
    logic [1:0]  hch;                 // channel of the radiance loop
    logic [11:0] hcode;
    logic        hdr_on;
    logic [63:0] den [3], accl [3], hval [3];
    logic [26:0] hrem [3];
    logic [6:0]  hstep;
    logic [35:0] cw_est;
    logic        sat_c, low_c;
    logic        rad_min_none;
    logic [47:0] rad_min, rad_max;
    // output
    logic [63:0] vscaled [3];
    logic [32:0] drem [3];
    logic [15:0] dq [3];
    logic [24:0] rx [3];
    logic [63:0] rnum [3], rden [3], rq [3];
    logic [64:0] rrem [3];
    logic [6:0]  rstep;
    logic        rphase;
    logic [4:0]  dstep;
    logic [7:0]  rgb [3];
    logic [95:0] pack;
    logic [3:0]  pack_n;
    logic [LWB-1:0] pack_word;
    // line write-out
    logic [31:0] wl_addr;
    logic [LWB:0] wl_left;
    logic [LWB-1:0] wl_word;
    logic [4:0]  wl_beats, wl_beat;
    logic [3:0]  last_bytes;
    logic [15:0] b_out;
    logic        wr_err;
    // adaptive Gaussian range term
    logic        adaptive, ranged;
    logic [32:0] range_recip;          // (2^32 + S/2) / S
    logic [2:0]  rcount, ri;           // contributions held, the one in work
    logic [33:0] rr [4][3];            // held r (u16.16 x gain, < 2^34) per contribution
    logic [14:0] rw [4];               // their LUT weights
    logic [33:0] rd [4];               // |Y_k - Y_0|, computed as each is held
    logic [33:0] luma0;                // Y_0, the reference's intensity
    logic [29:0] rc [4];               // LUT weight x range weight, u2.28
    logic [31:0] rtotal;               // N = sum rc
    logic [15:0] rothers;              // sum of the renormalized weights of k >= 1
    // LOG tone map: log2 of a u16.16 value v >= 1 as u5.16 through one shared datapath
    logic [1:0]  lch, lph;             // channel in work, its phase (normalize, ROM[i] read, ROM[i+1] read)
    logic [9:0]  li;                   // mantissa ROM index: the 10 bits below the leading one
    logic [15:0] lf;                   // the 16 bits below those (interpolation weight)
    logic [4:0]  lexp;                 // leading one's position - 16 (0 .. 24)
    logic [16:0] lt0;                  // ROM[li]
    logic [20:0] log_white;            // max(log2(2^16 + TONEMAP_WHITE), 1), once per frame
    logic [36:0] log_white_sat;        // log_white * 65535: (L << 16) at or above it saturates
    logic [7:0]  ridx;
    logic [14:0] rom_w, gq;
    logic [32:0] grem;
    logic [3:0]  gstep;
    // counters
    logic [63:0] rd_bytes;
    logic [31:0] wr_bytes, cycles, hits, misses, cov_n, high_n, low_n;

    assign dbg_cache_hits = hits;
    assign dbg_cache_misses = misses;
    assign dbg_state = {b_out[3:0], m_axi_awvalid, m_axi_wvalid, m_axi_arvalid, rd_quiet, 2'd0, state};
    assign irq = |(irq_status_q[1:0] & irq_enable_q[1:0]);

    // cache address split of the requested word
    logic [CIB-1:0] cw_index;
    logic [TAGW-1:0] cw_tag;
    logic cw_hit;
    assign cw_index = cw_addr[6 +: CIB];
    assign cw_tag = cw_addr[31:6+CIB];
    assign cw_hit = valid[cw_index] && tags[cw_index] == cw_tag;
    assign cb0_raddr = {cw_index, 2'(cw_addr[5:4] + {1'b0, cw_addr[3]})};
    assign cb1_raddr = {cw_index, cw_addr[5:4]};
    assign clo = cw_addr[3] ? cb1_q : cb0_q;  // word j, and j + 1, of the last lookup
    assign chi = cw_addr[3] ? cb0_q : cb1_q;

    // Prefetcher: walks the LUT ring ahead of the pixel loop (pf_ptr, from lrd up to lwr) and
    // requests each entry's source lines early, the ones the taps will look up: rows ty0 and
    // (fy != 0) ty1, bytes x0 * 6 .. x0 * 6 + 5 (+ 6 with fx != 0), so nothing the pixel loop
    // would not fetch. Phase 0 decodes an entry (camera 63 or out of range: none), phases 1-4
    // take one candidate line a cycle: present (valid or in flight with its tag) or a line in
    // flight at its index: skipped; else requested (waits for the grant). A line it replaces
    // that the pixel loop still wants is fetched again on demand (the loop checks every word).
    // At most PF_AHEAD words ahead: further, its lines replace more of those still wanted
    // (measured, ZCU104 64x32: 8 words gave K=2 37.4, K=4 50.2 cycles/px; 4: 32.8, 46.6; 2: 32.3, 54.3)
    localparam int unsigned PF_AHEAD = 4;
    logic        pf_en;
    logic [5:0]  pf_ptr;
    logic [2:0]  pf_ph;
    logic [31:0] pf_a0, pf_a1;             // first byte of the taps of rows ty0, ty1
    logic [3:0]  pf_span;                  // last byte needed - first: 5 or 11
    logic        pf_row1;
    logic [31:0] pf_cand;
    logic        pf_skip, pf_present;
    logic [CIB-1:0] pf_idx;
    logic [TAGW-1:0] pf_tag;
    always_comb begin
        case (pf_ph)
            3'd1: pf_cand = pf_a0;
            3'd3: pf_cand = pf_a1;
            default: pf_cand = (pf_ph == 3'd2 ? pf_a0 : pf_a1) + {28'd0, pf_span};
        endcase
        pf_skip = (pf_ph >= 3'd3 && !pf_row1) ||
                  (pf_ph == 3'd2 && pf_cand[31:6] == pf_a0[31:6]) || (pf_ph == 3'd4 && pf_cand[31:6] == pf_a1[31:6]);
        pf_idx = pf_cand[6 +: CIB];
        pf_tag = pf_cand[31:6+CIB];
        pf_present = tags[pf_idx] == pf_tag && (valid[pf_idx] || pending[pf_idx]);
        pf_req = PREFETCH && pf_en && pf_ph != 3'd0 && !pf_skip && !pf_present && !pending[pf_idx];
    end
    always_ff @(posedge aclk) begin
        if (!PREFETCH || !pf_en || (pf_ph == 3'd0 && 6'(pf_ptr - lrd) > 6'(lwr - lrd))) begin
            pf_ptr <= lrd;  // idle, or the pixel loop passed it
            pf_ph <= 3'd0;
        end else if (pf_ph == 3'd0) begin
            if (pf_ptr != lwr && 6'(pf_ptr - lrd) < 6'(PF_AHEAD)) begin
                begin : pf_decode
                    logic [37:0] e;
                    logic [3:0] pfx, pfy;
                    logic [12:0] x0, x1, y0, y1;
                    e = lbuf[pf_ptr[4:0]][37:0];
                    {pfx, pfy, x0, x1, y0, y1} = tap_origin(e[31:0], bilinear, cam_size_q);
                    pf_a0 <= cam_base_q[e[34:32]] + {19'd0, y0} * cam_stride_q + {19'd0, x0} * 32'd6;
                    pf_a1 <= cam_base_q[e[34:32]] + {19'd0, y1} * cam_stride_q + {19'd0, x0} * 32'd6;
                    pf_span <= pfx != 4'd0 && x1 != x0 ? 4'd11 : 4'd5;
                    pf_row1 <= pfy != 4'd0;
                    pf_ph <= e[37:32] != 6'd63 && {2'd0, e[37:32]} < lut_cams && e[37:35] == 3'd0 ? 3'd1 : 3'd0;
                end
                pf_ptr <= pf_ptr + 6'd1;
            end
        end else if (pf_skip || pf_present || pending[pf_idx] || pf_go) begin
            pf_ph <= pf_ph == 3'd4 ? 3'd0 : pf_ph + 3'd1;
        end
    end

    // contribution arithmetic (combinational helpers)
    logic [8:0] tap_w;
    always_comb begin
        case (tex)
            2'd0: tap_w = (9'd16 - {5'd0, fx}) * (9'd16 - {5'd0, fy});
            2'd1: tap_w = {5'd0, fx} * (9'd16 - {5'd0, fy});
            2'd2: tap_w = (9'd16 - {5'd0, fx}) * {5'd0, fy};
            default: tap_w = {5'd0, fx} * {5'd0, fy};
        endcase
    end
    // the next tap of weight > 0 after tex (tap 0 always has one; 1 needs fx, 2 fy, 3 both):
    // S_TACC addresses its lookup while it accumulates tex
    logic [1:0]  ntex;
    logic        ntex_none;
    always_comb begin
        ntex = 2'd0;
        ntex_none = 1'b1;
        case (tex)
            2'd0: if (fx != 4'd0) {ntex_none, ntex} = 3'd1; else if (fy != 4'd0) {ntex_none, ntex} = 3'd2;
            2'd1: if (fy != 4'd0) {ntex_none, ntex} = 3'd2;
            2'd2: if (fx != 4'd0) {ntex_none, ntex} = 3'd3;
            default: ;
        endcase
    end
    logic [1:0]  atex;                 // the tap addressed: tex, in S_TACC the next one
    logic [12:0] tap_x, tap_y;
    logic [31:0] tap_addr;
    assign atex = state == S_TACC ? ntex : tex;
    // S_TEX (tap 0) and S_TACC with a next tap start a tap's lookup
    logic        tap_look;
    assign tap_look = state == S_TEX || (state == S_TACC && !ntex_none);
    assign tap_x = atex[0] ? tx1 : tx0;
    assign tap_y = atex[1] ? ty1 : ty0;
    assign tap_addr = cam_base_q[camc] + {19'd0, tap_y} * cam_stride_q + {19'd0, tap_x} * 32'd6;

    // normalisation: q = floor(n / FS), n = max(s - black, 0) << 16, from the reciprocal
    logic [31:0] nnum [3];
    logic [31:0] qfix [3];
    logic [41:0] rgain [3];
    always_comb begin
        for (int c = 0; c < 3; c++) begin
            nnum[c] = (sval[c] > {5'd0, black}) ? {16'(sval[c] - {5'd0, black}), 16'd0} : 32'd0;
            qfix[c] = qest[c];
            if ({32'd0, nnum[c]} - 64'(qest[c]) * 64'(full_scale) >= 64'(full_scale)) qfix[c] = qest[c] + 32'd1;
            rgain[c] = 42'(({10'd0, qfix[c]} * {32'd0, gain}) >> 8);
        end
    end
    // Range term: intensity Y = (R + 2G + B) >> 2 of the contribution being held and its
    // distance to the reference's (S_NORM2), the distance index of contribution ri, its ROM
    // weight, and the operands of the three accumulate multipliers (the plain r * weight in
    // S_NORM2, a held r * renormalized weight in S_RGA / S_RGF).
    logic [35:0] luma_sum;
    logic [33:0] luma, rdist_new;
    logic [63:0] rprod;
    logic [36:0] rindex;
    always_comb begin
        luma_sum = {2'd0, rgain[0][33:0]} + {1'b0, rgain[1][33:0], 1'b0} + {2'd0, rgain[2][33:0]};
        luma = luma_sum[35:2];
        rdist_new = luma > luma0 ? luma - luma0 : luma0 - luma;
        rprod = 64'({30'd0, rd[ri[1:0]]} * {31'd0, range_recip});
        rindex = 37'((rprod + 64'h400_0000) >> 27);
    end
    stitcher_range_rom range_rom (.i(ridx), .w(rom_w));
    logic [41:0] macc_a [3];
    logic [14:0] macc_b;
    always_comb begin
        for (int c = 0; c < 3; c++)
            macc_a[c] = state == S_NORM2 ? rgain[c] : {8'd0, rr[state == S_RGF ? 2'd0 : ri[1:0]][c]};
        if (state == S_NORM2) macc_b = weight;
        else if (state == S_RGF) macc_b = rtotal != 32'd0 ? 15'(17'd16384 - {1'b0, rothers}) : rw[0];
        else macc_b = rtotal != 32'd0 ? gq : rw[ri[1:0]];
    end
    // the accumulate: one update of acc for all three states (the multipliers and the
    // accumulator's input mux are not repeated per state)
    logic macc_en;
    assign macc_en = (state == S_NORM2 && !hdr_on && !ranged) || state == S_RGA || state == S_RGF;
    // green inverse response, linear path: (min(z, white) - black)+ * 2^24 / FS
    logic [35:0] gnum, gfix;
    logic [12:0] zc;
    assign hcode = codes[hch];
    always_comb begin
        zc = ({1'b0, hcode} < white_code) ? {1'b0, hcode} : white_code;
        gnum = (zc > {1'b0, black}) ? {12'(zc - {1'b0, black}), 24'd0} : 36'd0;
        gfix = qg_est;
        if ({28'd0, gnum} - 64'(qg_est) * 64'(full_scale) >= 64'(full_scale)) gfix = qg_est + 36'd1;
    end
    logic [35:0] inv_g;
    logic [67:0] rad_prod;
    logic [47:0] rad;
    assign inv_g = hdr_ctrl_q[HDR_CTRL_RESPONSE_ENABLE_LSB] ? {4'd0, response_q} : gfix;
    assign rad_prod = {32'd0, inv_g} * {36'd0, inv_exp_q[camc]};
    // register bits and products this core does not read
    logic unused_ok;
    assign unused_ok = &{1'b0, irq_status_q[31:2], irq_enable_q[31:2], lut_k_q[31:3], levels_q[31:20],
                         levels_q[15:12], out_index_q[31:2], out_format_q[31:3], hdr_clip_q[31:28],
                         hdr_clip_q[15:12], resp_index_q[31:12], cw_addr[2:0], div_rem[49],
                         rad_prod[15:0], white_sq[15:0], luma_sum[1:0], pf_cand[5:0]};
    assign rad = rad_prod[67:64] != 4'd0 ? 48'hffff_ffff_ffff : rad_prod[63:16];

    // HDR merge of channel hch: code weight h(z) (u1.8; HAT, SAT or FLAT, 0 at or above
    // HDR_CLIP.HIGH except FLAT), the divisions by FS from the reciprocal as above
    logic signed [17:0] h_t, h_fs, h_m;
    logic        cw_zero, cw_hat;
    logic [26:0] cw_num;
    logic [35:0] cw_fix;
    logic [8:0]  cw;
    always_comb begin
        cw_hat = hdr_ctrl_q[2:1] == HDR_CTRL_WEIGHT_HAT;
        h_fs = $signed({1'b0, full_scale});
        h_t = $signed({6'd0, hcode}) - $signed({6'd0, black});
        if (cw_hat) h_m = (h_t < h_fs - h_t) ? h_t : h_fs - h_t;
        else h_m = h_fs - h_t;
        cw_zero = h_m <= 18'sd0;
        cw_num = cw_zero ? 27'd0 : cw_hat ? {2'd0, h_m[15:0], 9'd0} : {h_m[15:0], 11'd0};
        cw_fix = cw_est;
        if ({37'd0, cw_num} - 64'(cw_est) * 64'(full_scale) >= 64'(full_scale)) cw_fix = cw_est + 36'd1;
        if (hdr_ctrl_q[2:1] == HDR_CTRL_WEIGHT_FLAT) cw = 9'd256;
        else if (cw_zero || hcode >= hdr_clip_q[27:16]) cw = 9'd0;
        else cw = cw_fix > 36'd256 ? 9'd256 : cw_fix[8:0];
    end
    // E = min(radiance >> 8, 2^32 - 1) * gain >> 8 (u16.16), w = weight * h(z)
    logic [33:0] h_e;
    logic [23:0] h_w;
    assign h_e = 34'(({10'd0, rad[47:40] != 8'd0 ? 32'hffff_ffff : rad[39:8]} * {32'd0, gain}) >> 8);
    assign h_w = {9'd0, weight} * {15'd0, cw};

    // TONEMAP_WHITE, at least 1 (as the model), and REINHARD's max(W^2 >> 16, 1)
    logic [31:0] white;
    logic [63:0] white_sq;
    logic [47:0] white2;
    assign white = tm_white_q == 32'd0 ? 32'd1 : tm_white_q;
    assign white_sq = {32'd0, white} * {32'd0, white};
    assign white2 = white_sq[63:16] == 48'd0 ? 48'd1 : white_sq[63:16];

    // LOG: v = 2^16 + r (r <= 2^40, at most 41 bits) in O_LOG, 2^16 + TONEMAP_WHITE while the
    // frame's reciprocal is computed (S_RECIP). Leading one at bit msb (16 .. 40); v shifted up
    // so that it sits at bit 40: the model's 26 fraction bits are vn[39:14], i = vn[39:30],
    // f = vn[29:14]. m = (ROM[i] (2^16 - f) + ROM[i+1] f) >> 16 of the model is computed as
    // ROM[i] + ((ROM[i+1] - ROM[i]) f >> 16) (the same value: ROM[i] 2^16 is a multiple of 2^16),
    // a 7 x 16-bit multiply (consecutive entries differ by at most 93, stitcher_log2_rom.sv).
    logic [40:0] log_in;
    /* verilator lint_off UNUSEDSIGNAL */
    logic [40:0] log_vn;               // bit 40 is the leading one, [13:0] below the model's bits
    logic [22:0] log_interp;           // [15:0] are the fraction the model drops
    /* verilator lint_on UNUSEDSIGNAL */
    logic [5:0]  log_msb;
    logic [16:0] log_rom;
    logic [6:0]  log_delta;
    logic [20:0] log_val;              // (exponent << 16) + m, u5.16 (below 25 * 2^16)
    assign log_in = ostate == O_LOG ? 41'h1_0000 + vscaled[lch][40:0] : 41'h1_0000 + {9'd0, white};
    always_comb begin
        log_msb = 6'd16;
        for (int b = 17; b < 41; b++)
            if (log_in[b]) log_msb = 6'(b);
    end
    assign log_vn = log_in << (6'd40 - log_msb);
    // the ROM's read is registered: ROM[i] is addressed in phase 0 (from the normalized
    // value), ROM[i+1] in phase 1
    stitcher_log2_rom log2_rom (.clk(aclk), .i(lph == 2'd0 ? {1'b0, log_vn[39:30]} : {1'b0, li} + 11'd1),
                                .m(log_rom));
    assign log_delta = 7'(log_rom - lt0);
    assign log_interp = {16'd0, log_delta} * {7'd0, lf};
    assign log_val = {lexp, 16'd0} + {4'd0, lt0 + {10'd0, log_interp[22:16]}};
    // phases while log_run: 0 normalize (li, lf, lexp), 1 ROM[i], 2 ROM[i+1] and log_val valid;
    // back to 0 in any other cycle, so every run starts at phase 0
    logic log_run;
    assign log_run = ostate == O_LOG || (state == S_RECIP && div_n <= 6'd2);
    always_ff @(posedge aclk) begin
        if (!log_run || lph == 2'd2) lph <= 2'd0;
        else lph <= lph + 2'd1;
        if (log_run && lph == 2'd0) begin
            li <= log_vn[39:30];
            lf <= log_vn[29:14];
            lexp <= 5'(log_msb - 6'd16);
        end
        if (log_run && lph == 2'd1) lt0 <= log_rom;
    end

    // O_DIV's divisor: TONEMAP_WHITE (CLIP) or log_white (LOG)
    logic [31:0] div_white;
    assign div_white = tm_ctrl_q[1:0] == TONEMAP_CTRL_OPERATOR_LOG ? {11'd0, log_white} : white;

    // pixel packing
    logic [7:0] mono;
    logic [31:0] pix;
    assign mono = 8'(({8'd0, rgb[0]} * 16'd54 + {8'd0, rgb[1]} * 16'd183 + {8'd0, rgb[2]} * 16'd19 + 16'd128) >> 8);
    always_comb begin
        case (bpp)
            3'd1: pix = {24'd0, mono};
            3'd3: pix = {8'd0, rgb[2], rgb[1], rgb[0]};
            default: pix = {8'hff, rgb[0], rgb[1], rgb[2]};
        endcase
    end

    logic [2:0] fmt_bpp;
    always_comb begin
        case (out_format_q[2:0])
            3'd0: fmt_bpp = 3'd3;  // RGB888
            3'd1: fmt_bpp = 3'd4;  // XRGB8888
            3'd3: fmt_bpp = 3'd1;  // MONO8
            default: fmt_bpp = 3'd0;
        endcase
    end

    // LUT burst: at most 16 beats, the words left, up to the 4 KiB boundary
    logic [9:0] to4k;
    logic [4:0] lut_beats;
    assign to4k = 10'((13'h1000 - {1'b0, lut_ptr[11:0]}) >> 3);
    always_comb begin
        lut_beats = 5'd16;
        if (lut_left < 32'd16) lut_beats = lut_left[4:0];
        if ({22'd0, to4k} < {27'd0, lut_beats}) lut_beats = to4k[4:0];
    end
    // the request of each source: the demand miss (a line not in flight), the LUT ring's
    // next burst (while the frame runs), the prefetcher's line
    logic lut_fetch;
    assign lut_fetch = state != S_IDLE && state != S_FAIL;
    assign dm_req = state == S_CW && !cw_hit && !pending[cw_index];
    assign lut_req = lut_fetch && lut_left != 32'd0 &&
                     7'({1'b0, 6'(lwr - lrd)} + {1'b0, lut_flight} + {2'd0, lut_beats}) <= 7'd32;
    always_comb begin
        if (dm_req) begin
            req_addr = {cw_addr[31:6], 6'd0};
            req_beats = 5'd8;
            req_idx = cw_index;
        end else if (lut_req) begin
            req_addr = lut_ptr;
            req_beats = lut_beats;
            req_idx = cw_index;
        end else begin
            req_addr = {pf_cand[31:6], 6'd0};
            req_beats = 5'd8;
            req_idx = pf_idx;
        end
    end

    logic [9:0] wto4k;
    assign wto4k = 10'((13'h1000 - {1'b0, wl_addr[11:0]}) >> 3);

    logic [7:0] fail_code;
`define STITCHER_FAIL(c) begin fail_code <= c; state <= S_FAIL; end

    always_ff @(posedge aclk) begin
        irq_set <= 32'd0;
        rd_err_clear <= 1'b0;
        line_we <= 1'b0;
        if (state != S_IDLE) cycles <= cycles + 32'd1;
        // write responses
        if (m_axi_awvalid && m_axi_awready) begin
            if (!(m_axi_bvalid && m_axi_bready)) b_out <= b_out + 16'd1;
        end else if (m_axi_bvalid && m_axi_bready) b_out <= b_out - 16'd1;
        if (m_axi_bvalid && m_axi_bready && m_axi_bresp != 2'b00) wr_err <= 1'b1;
        // the read engine's bookkeeping: LUT ring fill, words in flight, cache line states
        if (beat_in && !head_dest) lwr <= lwr + 6'd1;
        lut_flight <= 6'(lut_flight + (lut_go ? {1'b0, lut_beats} : 6'd0) - ((beat_in && !head_dest) ? 6'd1 : 6'd0));
        if (lut_go) begin
            lut_ptr <= lut_ptr + {24'd0, lut_beats, 3'd0};
            lut_left <= lut_left - {27'd0, lut_beats};
        end
        if (dm_go || pf_go) begin
            tags[req_idx] <= dm_go ? cw_tag : pf_tag;
            valid[req_idx] <= 1'b0;
            pending[req_idx] <= 1'b1;
        end
        if (fill_done) begin
            valid[head_idx] <= 1'b1;
            pending[head_idx] <= 1'b0;
        end
        if (macc_en)
            for (int c = 0; c < 3; c++)
                acc[c] <= acc[c] + 64'(macc_a[c]) * 64'(macc_b);
        if (tap_look) begin  // a tap's address and the lookup of its first word
            tex_off <= tap_addr[2:0];
            cw_addr <= {tap_addr[31:3], 3'd0};
            tw2 <= 1'b0;
            cw_filled <= 1'b0;
        end
        if (!aresetn || soft_reset) begin
            state <= S_IDLE;
            status_r <= 32'd0;
            err_code_r <= 32'd0;
            crc_computed_r <= 32'd0;
            perf_cycles_r <= 32'd0;
            perf_rd_r <= 32'd0;
            perf_wr_r <= 32'd0;
            perf_frames_r <= 32'd0;
            stat_covered_r <= 32'd0;
            stat_high_r <= 32'd0;
            stat_low_r <= 32'd0;
            stat_rmin_r <= 32'd0;
            stat_rmax_r <= 32'd0;
            out_index_r <= 2'd0;
            resp_index_r <= 12'd0;
            ostate <= O_IDLE;
            m_axi_awvalid <= 1'b0;
            m_axi_wvalid <= 1'b0;
            m_axi_awaddr <= 32'd0;
            m_axi_awlen <= 8'd0;
            m_axi_wdata <= 64'd0;
            m_axi_wstrb <= 8'd0;
            m_axi_wlast <= 1'b0;
            if (!aresetn) begin
                b_out <= 16'd0;
                wr_err <= 1'b0;
            end
            hits <= 32'd0;
            misses <= 32'd0;
            valid <= '0;
            pending <= '0;
            pf_en <= 1'b0;
            lwr <= 6'd0;
            lrd <= 6'd0;
            if (!aresetn) lut_flight <= 6'd0;
        end else begin
            if (out_index_wr) out_index_r <= out_index_q[1:0];
            if (resp_index_wr) resp_index_r <= resp_index_q[11:0];
            else if (resp_data_wr) resp_index_r <= resp_index_r + 12'd1;
            case (state)
                S_IDLE: if (start && rd_quiet && b_out == 16'd0 && !m_axi_awvalid) begin
                    status_r <= {28'd0, status_r[STATUS_LUT_VALID_LSB], 2'b00, 1'b1};
                    cycles <= 32'd0;
                    hits <= 32'd0;
                    misses <= 32'd0;
                    valid <= '0;
                    pending <= '0;
                    pf_en <= 1'b0;
                    rd_err_clear <= 1'b1;
                    wr_err <= 1'b0;
                    bad_index <= 1'b0;
                    if (lut_size_q < 32'd128 || lut_hi_q != 32'd0 || lut_lo_q[2:0] != 3'd0) begin
                        `STITCHER_FAIL(ERR_CODE_CODE_DDR_READ)
                    end else begin
                        lut_ptr <= lut_lo_q;
                        lut_left <= 32'd6;
                        lwr <= 6'd0;
                        lrd <= 6'd0;
                        hcount <= 3'd0;
                        lw_ret <= S_HDR;
                        state <= S_LW;
                    end
                end
                // ---- LUT word subroutine: lw_word <= next LUT word, then lw_ret
                S_LW: if (lrd != lwr) begin
                    lw_word <= lbuf[lrd[4:0]];
                    lrd <= lrd + 6'd1;
                    state <= lw_ret;
                end
                S_HDR: begin
                    hw[hcount] <= lw_word;
                    hcount <= hcount + 3'd1;
                    state <= hcount == 3'd5 ? S_HCHK : S_LW;
                end
                S_HCHK: begin
                    header_bytes <= hw[0][63:48];
                    lut_w <= hw[1][31:0];
                    lut_h <= hw[1][63:32];
                    lut_kk <= hw[2][7:0];
                    lut_cams <= hw[2][15:8];
                    entry_bytes <= hw[3][31:0];
                    sigma_r <= hw[5][47:32];
                    wh_prod <= {32'd0, hw[1][31:0]} * {32'd0, hw[1][63:32]};
                    if (rd_err) `STITCHER_FAIL(ERR_CODE_CODE_DDR_READ)
                    else if (hw[0][31:0] != LUT_MAGIC || hw[0][47:32] != 16'd1) `STITCHER_FAIL(ERR_CODE_CODE_LUT_FORMAT)
                    else state <= S_HSIZE;
                end
                S_HSIZE: begin
                    if (header_bytes < 16'd128 || header_bytes[2:0] != 3'd0 ||
                        {17'd0, header_bytes} + {1'b0, entry_bytes} != {1'b0, lut_size_q} ||
                        {43'd0, entry_bytes} != ({11'd0, wh_prod} * {67'd0, lut_kk}) << 3) begin
                        `STITCHER_FAIL(ERR_CODE_CODE_LUT_SIZE)
                    end else begin
                        lut_ptr <= lut_lo_q + {16'd0, header_bytes};
                        lut_left <= {3'd0, entry_bytes[31:3]};
                        lwr <= 6'd0;
                        lrd <= 6'd0;
                        crc <= 32'hffff_ffff;
                        crc_left <= {3'd0, entry_bytes[31:3]};
                        state <= entry_bytes == 32'd0 ? S_CRCDONE : S_CRC;
                    end
                end
                S_CRC: if (lrd != lwr) begin  // a word a cycle from the LUT ring
                    crc <= crc_word(crc, lbuf[lrd[4:0]]);
                    lrd <= lrd + 6'd1;
                    crc_left <= crc_left - 32'd1;
                    if (crc_left == 32'd1) state <= S_CRCDONE;
                end
                S_CRCDONE: if (rd_quiet) begin
                    crc_computed_r <= ~crc;
                    if (rd_err) `STITCHER_FAIL(ERR_CODE_CODE_DDR_READ)
                    else if (~crc != lut_crc_q) begin
                        err_code_r <= {24'd0, ERR_CODE_CODE_LUT_CRC};
                        status_r <= 32'd1 << STATUS_ERROR_LSB;
                        irq_set[IRQ_STATUS_ERROR_LSB] <= 1'b1;
                        state <= S_IDLE;
                    end else begin
                        status_r <= (32'd1 << STATUS_LUT_VALID_LSB) | 32'd1;
                        state <= S_CHECK;
                    end
                end
                S_CHECK: begin
                    bpp <= fmt_bpp;
                    bilinear <= ctrl_q[CTRL_BILINEAR_LSB];
                    hdr_on <= ctrl_q[CTRL_HDR_ENABLE_LSB];
                    tonemap <= ctrl_q[CTRL_TONEMAP_ENABLE_LSB];
                    gamma <= tm_ctrl_q[TONEMAP_CTRL_GAMMA_ENABLE_LSB];
                    fb_sel <= out_index_r[0];
                    fb_addr <= out_addr_q[out_index_r[0]];
                    full_scale <= 17'((17'd1 << levels_q[19:16]) - 17'd1 - {5'd0, levels_q[11:0]});
                    black <= levels_q[11:0];
                    white_code <= 13'((17'd1 << levels_q[19:16]) - 17'd1);
                    if ({5'd0, lut_kk} != {10'd0, lut_k_q[2:0]} || lut_kk == 8'd0 || lut_kk > 8'(MAX_K))
                        `STITCHER_FAIL(ERR_CODE_CODE_LUT_FORMAT)
                    else if (lut_w != out_w_q || lut_h != out_h_q)
                        `STITCHER_FAIL(ERR_CODE_CODE_BAD_GEOMETRY)
                    else if (fmt_bpp == 3'd0)
                        `STITCHER_FAIL(ERR_CODE_CODE_BAD_GEOMETRY)
                    else if ({32'd0, out_stride_q} < {32'd0, lut_w} * {61'd0, fmt_bpp} ||
                             out_stride_q[5:0] != 6'd0 || out_addr_q[out_index_r[0]][5:0] != 6'd0)
                        `STITCHER_FAIL(ERR_CODE_CODE_DDR_WRITE)
                    else if (ctrl_q[CTRL_TONEMAP_ENABLE_LSB] && tm_ctrl_q[1:0] > 2'd2)
                        `STITCHER_FAIL(ERR_CODE_CODE_LUT_FORMAT)
                    else if ({5'd0, levels_q[11:0]} >= 17'((17'd1 << levels_q[19:16]) - 17'd1) ||
                             cam_size_q[15:0] == 16'd0 || cam_size_q[31:16] == 16'd0 ||
                             {16'd0, cam_stride_q} < {32'd0, cam_size_q[15:0]} * 48'd6)
                        `STITCHER_FAIL(ERR_CODE_CODE_BAD_GEOMETRY)
                    else if (ctrl_q[CTRL_HDR_ENABLE_LSB] && hdr_ctrl_q[2:1] > 2'd2)
                        `STITCHER_FAIL(ERR_CODE_CODE_LUT_FORMAT)
                    // not implemented in this core: stop instead of writing wrong pixels
                    // (multi-band blending exists in the model only: multiband.md)
                    else if (lut_w > 32'(MAX_OUT_WIDTH) || mb_ctrl_q[MB_CTRL_ENABLE_LSB])
                        `STITCHER_FAIL(ERR_CODE_CODE_BAD_GEOMETRY)
                    else begin
                        div_rem <= 50'd0;
                        div_n <= 6'd0;
                        recip <= 49'd0;
                        adaptive <= ctrl_q[3:2] == CTRL_BLEND_GAUSSIAN && !ctrl_q[CTRL_HDR_ENABLE_LSB] &&
                                    sigma_r != 16'd0 && lut_kk <= 8'd4;
                        range_recip <= 33'd0;
                        rd_bytes <= {32'd0, lut_size_q};
                        wr_bytes <= 32'd0;
                        cov_n <= 32'd0;
                        high_n <= 32'd0;
                        low_n <= 32'd0;
                        rad_min_none <= 1'b1;
                        rad_min <= 48'd0;
                        rad_max <= 48'd0;
                        lut_ptr <= lut_lo_q + {16'd0, header_bytes};
                        lut_left <= {3'd0, entry_bytes[31:3]};
                        lwr <= 6'd0;
                        lrd <= 6'd0;
                        pf_en <= 1'b1;
                        state <= S_RECIP;
                    end
                end
                S_RECIP: begin  // restoring division 2^48 / full_scale, one bit a cycle
                    begin : recip_step
                        logic [50:0] q;
                        q = div_step({div_rem[48:0], div_n == 6'd0 ? 1'b1 : 1'b0}, {33'd0, full_scale});
                        div_rem <= q[49:0];
                        recip <= {recip[47:0], q[50]};
                    end
                    // meanwhile log_white through the LOG datapath (log_run for div_n 0 .. 2)
                    if (div_n == 6'd2) log_white <= log_val == 21'd0 ? 21'd1 : log_val;
                    if (div_n == 6'd3) log_white_sat <= {log_white, 16'd0} - {16'd0, log_white};
                    div_n <= div_n + 6'd1;
                    if (div_n == 6'd48) begin
                        pu <= 32'd0;
                        pv <= 32'd0;
                        pack_n <= 4'd0;
                        pack <= 96'd0;
                        pack_word <= '0;
                        div_rem <= 50'd0;
                        div_n <= 6'd0;
                        state <= lut_w == 32'd0 || lut_h == 32'd0 ? S_DRAIN : adaptive ? S_SRECIP : S_PIX;
                    end
                end
                S_SRECIP: begin  // RECIP = (2^32 + S/2) / S, numerator bit 32 - div_n a cycle
                    begin : srecip_step
                        logic [32:0] n;
                        logic [50:0] q;
                        n = 33'h1_0000_0000 + {18'd0, sigma_r[15:1]};
                        q = div_step({33'd0, div_rem[15:0], n[6'd32 - div_n]}, {34'd0, sigma_r});
                        div_rem <= q[49:0];  // < sigma_r
                        range_recip <= {range_recip[31:0], q[50]};
                    end
                    div_n <= div_n + 6'd1;
                    if (div_n == 6'd32) state <= S_PIX;
                end
                S_PIX: begin
                    acc[0] <= 64'd0;
                    acc[1] <= 64'd0;
                    acc[2] <= 64'd0;
                    for (int c = 0; c < 3; c++) begin
                        den[c] <= 64'd0;
                        accl[c] <= 64'd0;
                    end
                    slot <= 3'd0;
                    rcount <= 3'd0;
                    any <= 1'b0;
                    all_sat <= 1'b1;
                    all_low <= 1'b1;
                    state <= S_DEC;
                end
                S_DEC: if (lrd != lwr) begin  // the slot's entry, straight from the LUT ring
                    lrd <= lrd + 6'd1;
                    camc <= ent[34:32];
                    weight <= ent[53:39];
                    if (slot == 3'd0) ranged <= adaptive && ent[38];
                    gain <= ent[63:54];
                    {fx, fy, tx0, tx1, ty0, ty1} <= tap_origin(ent[31:0], bilinear, cam_size_q);
                    tex <= 2'd0;
                    tsum[0] <= 27'd0;
                    tsum[1] <= 27'd0;
                    tsum[2] <= 27'd0;
                    if (ent[37:32] == 6'd63) state <= S_SLOT;
                    else if ({2'd0, ent[37:32]} >= lut_cams || ent[37:35] != 3'd0) begin
                        bad_index <= 1'b1;
                        state <= S_SLOT;
                    end else state <= S_TEX;
                end
                S_TEX: state <= S_CW;  // tap 0 (its weight (16 - fx)(16 - fy) > 0): tap_look
                S_W1: begin  // the tap's first word (the line's last), then its second's lookup
                    w0 <= clo;
                    cw_addr <= cw_addr + 32'd8;
                    tw2 <= 1'b1;
                    cw_filled <= 1'b0;
                    state <= S_CW;
                end
                // ---- cache lookup: words j and j + 1 of the line at cw_addr in clo/chi in the
                // next state (read at the edge that found the line valid). A lookup that does not
                // find its line is a miss (counted once); the line is requested (dm_req) unless
                // in flight. A tap whose 6 bytes continue into the next line takes two lookups.
                S_CW: begin
                    if (cw_hit) begin
                        if (!cw_filled) hits <= hits + 32'd1;
                        state <= !tw2 && tex_off > 3'd2 && cw_addr[5:3] == 3'd7 ? S_W1 : S_TACC;
                    end else begin
                        if (!cw_filled) misses <= misses + 32'd1;
                        cw_filled <= 1'b1;
                    end
                end
                S_TACC: begin
                    begin : tacc
                        logic [47:0] t;
                        t = tex_off <= 3'd2 ? 48'(clo >> {tex_off, 3'b000})
                          : tw2 ? 48'({clo, w0} >> {tex_off, 3'b000}) : 48'({chi, clo} >> {tex_off, 3'b000});
                        tsum[0] <= tsum[0] + {11'd0, t[15:0]} * {18'd0, tap_w};
                        tsum[1] <= tsum[1] + {11'd0, t[31:16]} * {18'd0, tap_w};
                        tsum[2] <= tsum[2] + {11'd0, t[47:32]} * {18'd0, tap_w};
                    end
                    if (!ntex_none) tex <= ntex;
                    state <= ntex_none ? S_NORM1 : S_CW;  // the next tap's lookup: tap_look
                end
                S_NORM1: begin
                    begin : norm1
                        logic [16:0] s [3];
                        logic [31:0] n;
                        logic sat, low;
                        sat = 1'b0;
                        low = 1'b1;
                        for (int c = 0; c < 3; c++) begin
                            s[c] = 17'((tsum[c] + 27'd128) >> 8);
                            sval[c] <= s[c];
                            n = (s[c] > {5'd0, black}) ? {16'(s[c] - {5'd0, black}), 16'd0} : 32'd0;
                            qest[c] <= 32'(({17'd0, n} * {32'd0, recip}) >> 48);
                            if (s[c] >= {5'd0, hdr_clip_q[27:16]}) sat = 1'b1;
                            if (s[c] > {5'd0, hdr_clip_q[11:0]}) low = 1'b0;
                        end
                        sat_c <= sat;
                        low_c <= low;
                        for (int c = 0; c < 3; c++)
                            codes[c] <= s[c] > 17'd4095 ? 12'd4095 : s[c][11:0];
                    end
                    any <= 1'b1;
                    rd_bytes <= rd_bytes + (bilinear ? 64'd24 : 64'd6);
                    state <= S_NORM2;
                end
                S_NORM2: begin
                    if (!hdr_on && ranged) begin  // held until the pixel's slots are fetched
                        for (int c = 0; c < 3; c++)
                            rr[rcount[1:0]][c] <= rgain[c][33:0];
                        rw[rcount[1:0]] <= weight;
                        rcount <= rcount + 3'd1;
                        if (rcount == 3'd0) luma0 <= luma;
                        rd[rcount[1:0]] <= rcount == 3'd0 ? 34'd0 : rdist_new;
                    end
                    all_sat <= all_sat && sat_c;
                    all_low <= all_low && low_c;
                    hch <= hdr_on ? 2'd0 : 2'd1;  // LDR: green only, for the statistics
                    state <= S_HA;
                end
                // ---- radiance of channel hch (the statistics' green, every channel for HDR)
                S_HA: begin
                    response_raddr <= hcode;
                    state <= S_HB;
                end
                S_HB: begin
                    qg_est <= 36'(({64'd0, gnum} * {51'd0, recip}) >> 48);
                    cw_est <= 36'(({49'd0, cw_num} * {27'd0, recip}) >> 48);
                    state <= S_RAD;
                end
                S_RAD: begin
                    if (hdr_on) begin
                        acc[hch] <= acc[hch] + {6'd0, h_e} * {40'd0, h_w};
                        den[hch] <= den[hch] + {40'd0, h_w};
                        accl[hch] <= accl[hch] + {30'd0, h_e} * {49'd0, weight};
                    end
                    hch <= hch + 2'd1;
                    if (hdr_on && hch != 2'd2) state <= S_HA;
                    else state <= S_SLOT;
                    if (hch == 2'd1 && !sat_c && !low_c) begin
                        if (rad != 48'd0 && (rad_min_none || rad < rad_min)) begin
                            rad_min <= rad;
                            rad_min_none <= 1'b0;
                        end
                        if (rad > rad_max) rad_max <= rad;
                    end
                end
                S_SLOT: begin
                    slot <= slot + 3'd1;
                    if ({5'd0, slot} + 8'd1 == lut_kk) begin
                        hstep <= 7'd0;
                        for (int c = 0; c < 3; c++) begin
                            hrem[c] <= 27'd0;
                            hval[c] <= 64'd0;
                        end
                        ri <= 3'd0;
                        rtotal <= 32'd0;
                        rothers <= 16'd0;
                        state <= hdr_on ? S_HDIV : ranged && rcount != 3'd0 ? S_RG : S_VAL;
                    end
                    else state <= S_DEC;
                end
                // ---- range term: c_k = weight_k * RANGE[i_k], N = sum c_k
                S_RG: begin
                    ridx <= rindex > 37'd255 ? 8'd255 : rindex[7:0];
                    state <= S_RG2;
                end
                S_RG2: begin
                    rc[ri[1:0]] <= {15'd0, rw[ri[1:0]]} * {15'd0, rom_w};
                    rtotal <= rtotal + {17'd0, rw[ri[1:0]]} * {17'd0, rom_w};
                    ri <= ri + 3'd1;
                    state <= ri + 3'd1 == rcount ? S_RGD : S_RG;
                    if (ri + 3'd1 == rcount) ri <= 3'd1;
                end
                // w_k = (c_k << 14) / N for k >= 1: the first step compares c_k (<= N) itself
                S_RGD: begin
                    grem <= {3'd0, rc[ri[1:0]]};
                    gq <= 15'd0;
                    gstep <= 4'd0;
                    if (ri == rcount) state <= S_RGF;
                    else if (rtotal == 32'd0) state <= S_RGA;  // keeps the LUT weight
                    else state <= S_RGQ;
                end
                S_RGQ: begin
                    begin : rdiv_step
                        /* verilator lint_off UNUSEDSIGNAL */
                        logic [50:0] q;  // remainder < N < 2^32: bits 49:33 are 0
                        /* verilator lint_on UNUSEDSIGNAL */
                        q = div_step({17'd0, gstep == 4'd0 ? grem : {grem[31:0], 1'b0}}, {18'd0, rtotal});
                        grem <= q[32:0];
                        gq <= {gq[13:0], q[50]};
                    end
                    gstep <= gstep + 4'd1;
                    if (gstep == 4'd14) state <= S_RGA;
                end
                S_RGA: begin  // acc += r_k w_k (macc_en)
                    rothers <= rothers + {1'b0, macc_b};
                    ri <= ri + 3'd1;
                    state <= S_RGD;
                end
                S_RGF: begin  // acc += r_0 w_0 (macc_en), w_0 = 16384 - sum w_k (or slot 0's LUT weight when N = 0)
                    state <= S_VAL;
                end
                S_HDIV: begin  // r = acc / den (64 steps), or accl >> 14 when every w was 0
                    if (hstep == 7'd64) begin
                        for (int c = 0; c < 3; c++)
                            if (den[c] == 64'd0) hval[c] <= accl[c] >> 14;
                        state <= S_VAL;
                    end else begin
                        for (int c = 0; c < 3; c++) begin
                            if ({hrem[c], acc[c][6'(7'd63 - hstep)]} >= {2'd0, den[c][25:0]}) begin
                                hrem[c] <= 27'({hrem[c], acc[c][6'(7'd63 - hstep)]} - {2'd0, den[c][25:0]});
                                hval[c] <= {hval[c][62:0], 1'b1};
                            end else begin
                                hrem[c] <= 27'({hrem[c], acc[c][6'(7'd63 - hstep)]});
                                hval[c] <= {hval[c][62:0], 1'b0};
                            end
                        end
                    end
                    hstep <= hstep + 7'd1;
                end
                S_VAL: if (ostate == O_IDLE) begin  // hand the pixel to the output stage
                    for (int c = 0; c < 3; c++) begin
                        begin : scale
                            /* verilator lint_off UNUSEDSIGNAL */
                            logic [63:0] p;
                            /* verilator lint_on UNUSEDSIGNAL */
                            logic [47:0] r;
                            p = 64'((hdr_on ? hval[c] : acc[c] >> 14) * {32'd0, tm_scale_q});
                            r = p[63:16];
                            vscaled[c] <= r > 48'h100_0000_0000 ? 64'h100_0000_0000 : {16'd0, r};
                        end
                    end
                    if (any) begin
                        cov_n <= cov_n + 32'd1;
                        if (all_sat) high_n <= high_n + 32'd1;
                        if (all_low) low_n <= low_n + 32'd1;
                    end
                    ostate <= O_TM;
                    pu <= pu + 32'd1;
                    state <= pu + 32'd1 == lut_w ? S_FLUSH : S_PIX;
                end
                S_FLUSH: if (ostate == O_IDLE) begin  // the line's last pixel packed
                    if (pack_n != 4'd0) begin
                        line_we <= 1'b1;
                        line_waddr <= pack_word;
                        line_wdata <= pack[63:0];
                    end
                    begin : line_len
                        logic [LWB+3:0] bytes;
                        bytes = (LWB+4)'(lut_w * {29'd0, bpp});
                        wl_left <= (LWB+1)'((bytes + (LWB+4)'(7)) >> 3);
                        last_bytes <= bytes[2:0] == 3'd0 ? 4'd8 : {1'b0, bytes[2:0]};
                        wr_bytes <= wr_bytes + 32'(bytes);
                    end
                    wl_addr <= fb_addr + pv * out_stride_q;
                    wl_word <= '0;
                    state <= S_WL_AW;
                end
                S_WL_AW: begin
                    if (!m_axi_awvalid) begin
                        begin : burst
                            logic [4:0] b;
                            b = 5'd16;
                            if (wl_left < (LWB+1)'(16)) b = 5'(wl_left);
                            if ({22'd0, wto4k} < {27'd0, b}) b = wto4k[4:0];
                            wl_beats <= b;
                            m_axi_awlen <= {3'd0, b - 5'd1};
                        end
                        m_axi_awaddr <= wl_addr;
                        m_axi_awvalid <= 1'b1;
                    end else if (m_axi_awready) begin
                        m_axi_awvalid <= 1'b0;
                        wl_addr <= wl_addr + {24'd0, wl_beats, 3'd0};
                        wl_beat <= 5'd0;
                        state <= S_WL_RD;
                    end
                end
                S_WL_RD: begin
                    line_raddr <= wl_word;
                    state <= S_WL_RD2;
                end
                S_WL_RD2: state <= S_WL_W;
                S_WL_W: begin
                    if (!m_axi_wvalid) begin
                        m_axi_wvalid <= 1'b1;
                        m_axi_wdata <= line_q;
                        m_axi_wlast <= wl_beat + 5'd1 == wl_beats;
                        m_axi_wstrb <= wl_left == (LWB+1)'(1) ? 8'((9'd1 << last_bytes) - 9'd1) : 8'hff;
                    end else if (m_axi_wready) begin
                        m_axi_wvalid <= 1'b0;
                        wl_word <= wl_word + 1'b1;
                        wl_left <= wl_left - 1'b1;
                        wl_beat <= wl_beat + 5'd1;
                        if (wl_left == (LWB+1)'(1)) state <= S_LINE;
                        else if (wl_beat + 5'd1 == wl_beats) state <= S_WL_AW;
                        else state <= S_WL_RD;
                    end
                end
                S_LINE: begin
                    pu <= 32'd0;
                    pv <= pv + 32'd1;
                    pack_n <= 4'd0;
                    pack <= 96'd0;
                    pack_word <= '0;
                    state <= pv + 32'd1 == lut_h ? S_DRAIN : S_PIX;
                end
                S_DRAIN: if (b_out == 16'd0 && rd_quiet && !m_axi_awvalid && !m_axi_wvalid) begin
                    pf_en <= 1'b0;
                    state <= S_FIN;
                end
                S_FIN: begin
                    if (rd_err) `STITCHER_FAIL(ERR_CODE_CODE_DDR_READ)
                    else if (wr_err) `STITCHER_FAIL(ERR_CODE_CODE_DDR_WRITE)
                    else if (bad_index) `STITCHER_FAIL(ERR_CODE_CODE_CAM_INDEX)
                    else begin
                        if (out_index_r[1]) out_index_r[0] <= ~fb_sel;
                        perf_cycles_r <= cycles;
                        perf_rd_r <= rd_bytes[63:32] != 32'd0 ? 32'hffff_ffff : rd_bytes[31:0];
                        perf_wr_r <= wr_bytes;
                        perf_frames_r <= perf_frames_r + 32'd1;
                        stat_covered_r <= cov_n;
                        stat_high_r <= high_n;
                        stat_low_r <= low_n;
                        stat_rmin_r <= rad_min_none ? 32'd0 : (rad_min[47:32] != 16'd0 ? 32'hffff_ffff : rad_min[31:0]);
                        stat_rmax_r <= rad_max[47:40] != 8'd0 ? 32'hffff_ffff : rad_max[39:8];
                        err_code_r <= 32'd0;
                        status_r <= (32'd1 << STATUS_DONE_LSB) | (32'd1 << STATUS_LUT_VALID_LSB);
                        irq_set[IRQ_STATUS_DONE_LSB] <= 1'b1;
                        state <= S_IDLE;
                    end
                end
                S_FAIL: begin
                    err_code_r <= {24'd0, fail_code};
                    status_r <= {28'd0, status_r[STATUS_LUT_VALID_LSB], 3'b100};
                    irq_set[IRQ_STATUS_ERROR_LSB] <= 1'b1;
                    state <= S_IDLE;
                end
                default: state <= S_IDLE;
            endcase
            // ---- output stage: tone map, code, packing of the pixel S_VAL handed over
            // (vscaled), while the main FSM fetches the next pixel's contributions
            case (ostate)
                O_TM: begin
                    for (int c = 0; c < 3; c++) begin
                        drem[c] <= {1'b0, vscaled[c][31:0]};
                        dq[c] <= 16'd0;
                        if (!tonemap) tval[c] <= vscaled[c] > 64'd65535 ? 16'hffff : vscaled[c][15:0];
                        else if ({vscaled[c][47:0], 16'd0} >= 64'(white) * 64'd65535) tval[c] <= 16'hffff;
                        else tval[c] <= 16'd0;
                    end
                    dstep <= 5'd0;
                    // REINHARD: x = min(r, 2^24); (x << 16) / W^2 first
                    for (int c = 0; c < 3; c++) begin
                        rx[c] <= vscaled[c] > 64'h100_0000 ? 25'h100_0000 : vscaled[c][24:0];
                        rnum[c] <= (vscaled[c] > 64'h100_0000 ? 64'h100_0000 : {39'd0, vscaled[c][24:0]}) << 16;
                        rden[c] <= {16'd0, white2};
                        rq[c] <= 64'd0;
                        rrem[c] <= 65'd0;
                    end
                    rstep <= 7'd0;
                    rphase <= 1'b0;
                    lch <= 2'd0;
                    ostate <= !tonemap ? O_GAM : tm_ctrl_q[1:0] == TONEMAP_CTRL_OPERATOR_REINHARD ? O_RDIV :
                              tm_ctrl_q[1:0] == TONEMAP_CTRL_OPERATOR_LOG ? O_LOG : O_DIV;
                end
                O_LOG: begin  // L = log2(2^16 + r) per channel, 3 cycles each; then O_DIV's L / log_white
                    if (lph == 2'd2) begin
                        // min((L << 16) / log_white, 65535): saturation first, else L < log_white
                        // and the 16 steps of O_DIV give the quotient
                        drem[lch] <= {12'd0, log_val};
                        tval[lch] <= {log_val, 16'd0} >= log_white_sat ? 16'hffff : 16'd0;
                        lch <= lch + 2'd1;
                        if (lch == 2'd2) ostate <= O_DIV;
                    end
                end
                O_RDIV: begin  // REINHARD's two divisions, 64 steps each, three channels at once
                    if (rstep == 7'd64) begin
                        for (int c = 0; c < 3; c++) begin
                            begin : reinhard
                                logic [63:0] q1, num;
                                q1 = rq[c] > 64'h100_0000 ? 64'h100_0000 : rq[c];
                                num = ({39'd0, rx[c]} * (64'd65536 + q1)) >> 16;
                                if (!rphase) begin
                                    rnum[c] <= num << 16;
                                    rden[c] <= 64'd65536 + {39'd0, rx[c]};
                                end else begin
                                    tval[c] <= rq[c] > 64'd65535 ? 16'hffff : rq[c][15:0];
                                end
                            end
                            rq[c] <= 64'd0;
                            rrem[c] <= 65'd0;
                        end
                        rstep <= 7'd0;
                        rphase <= 1'b1;
                        if (rphase) ostate <= O_GAM;
                    end else begin
                        for (int c = 0; c < 3; c++) begin
                            if ({rrem[c][63:0], rnum[c][6'(7'd63 - rstep)]} >= {1'b0, rden[c]}) begin
                                rrem[c] <= {rrem[c][63:0], rnum[c][6'(7'd63 - rstep)]} - {1'b0, rden[c]};
                                rq[c] <= {rq[c][62:0], 1'b1};
                            end else begin
                                rrem[c] <= {rrem[c][63:0], rnum[c][6'(7'd63 - rstep)]};
                                rq[c] <= {rq[c][62:0], 1'b0};
                            end
                        end
                        rstep <= rstep + 7'd1;
                    end
                end
                O_DIV: begin  // (r << 16) / white (CLIP) or (L << 16) / log_white (LOG), below saturation, 16 steps in 8 cycles
                    if (dstep == 5'd16) begin
                        for (int c = 0; c < 3; c++)
                            if (tval[c] != 16'hffff) tval[c] <= dq[c];
                        ostate <= O_GAM;
                    end else begin  // two quotient bits a cycle
                        for (int c = 0; c < 3; c++)
                            {drem[c], dq[c]} <= clip_step(clip_step({drem[c], dq[c]}, div_white), div_white);
                    end
                    dstep <= dstep + 5'd2;
                end
                O_GAM: begin
                    for (int c = 0; c < 3; c++) begin
                        begin : code_c
                            logic [23:0] m;
                            /* verilator lint_off UNUSEDSIGNAL */
                            logic [47:0] q;
                            /* verilator lint_on UNUSEDSIGNAL */
                            m = 24'({8'd0, tval[c]} * 24'd255 + 24'd32767);
                            q = ({24'd0, m} + 48'd1) * 48'd65537;
                            rgb[c] <= gamma ? gcode[c] : q[39:32];
                        end
                    end
                    ostate <= O_PACK;
                end
                O_PACK: begin
                    begin : packing
                        logic [95:0] p;
                        logic [3:0] n;
                        p = pack | ({64'd0, pix} << {pack_n, 3'b000});
                        n = pack_n + {1'b0, bpp};
                        if (n >= 4'd8) begin
                            line_we <= 1'b1;
                            line_waddr <= pack_word;
                            line_wdata <= p[63:0];
                            pack_word <= pack_word + 1'b1;
                            pack <= p >> 64;
                            pack_n <= n - 4'd8;
                        end else begin
                            pack <= p;
                            pack_n <= n;
                        end
                    end
                    ostate <= O_IDLE;
                end
                default: ;
            endcase
        end
    end
endmodule
