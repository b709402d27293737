// vtc: video timing controller of the HDMI output. Registers: ip/vtc.json (bank
// panohead_vtc_regs generated from it); behaviour as the emulated VtcModel
// (hal/emu/src/vtc_model.cpp), which tests/rtl checks.
//
// Two clock domains. The registers live on aclk; the generator runs on pclk, the pixel clock
// from the clock synthesiser (an MMCM programmed to PIXEL_CLOCK_KHZ, whose lock output comes
// in as pclk_locked). The timing registers are quasi-static: the generator copies them at
// every frame start (so new timing takes effect at the next frame, as the model says), and
// ENABLE, LOCKED, IN_VBLANK and the frame starts cross through two-flop synchronisers (frame
// starts as a toggle). A frame is H_TOTAL x V_TOTAL pixel clocks, active video first:
//   line:  H_ACTIVE pixels (de), H_FP, H_SYNC (hsync active), H_BP
//   frame: V_ACTIVE lines, V_FP, V_SYNC lines (vsync active), V_BP
// STATUS.LOCKED = pclk_locked and a timing the generator can run: every part non-zero and
// both totals at most 16384 (the emulator also refuses refresh rates outside 1..240 Hz, which
// is the clock synthesiser's business: it does not lock). FRAME_COUNT counts frame starts
// after the first, i.e. one per completed frame, as the model does.
`include "camhead_axi_lite.svh"
module vtc (
    input  logic        aclk,
    input  logic        aresetn,
    `CAMHEAD_AXIL_SLAVE_PORTS(16),
    output logic [31:0] pixel_clock_khz, // to the clock synthesiser's reconfiguration logic
    output logic        vblank_start,    // aclk: one tick when a frame's active lines end
    // pixel clock domain
    input  logic        pclk,
    input  logic        pclk_locked,
    output logic        hsync,
    output logic        vsync,
    output logic        de,
    output logic [13:0] x,               // pixel of the line (valid while de)
    output logic [13:0] y,               // line of the frame (valid while de)
    output logic        sof               // one pclk at the first active pixel of a frame
);
`include "vtc_defs.svh"

    logic [31:0] ctrl_q, polarity_q, khz_q;
    logic [31:0] h_active_q, h_fp_q, h_sync_q, h_bp_q, v_active_q, v_fp_q, v_sync_q, v_bp_q;
    logic ctrl_wr;
    logic [9:0] wr_unused;
    logic [31:0] status_i, h_total, v_total, frame_count;
    logic soft_reset;

    panohead_vtc_regs regs (
        .aclk, .aresetn, .sw_reset(soft_reset),
        .CTRL_q(ctrl_q), .CTRL_wr(ctrl_wr), .STATUS_i(status_i),
        .POLARITY_q(polarity_q), .POLARITY_wr(wr_unused[0]),
        .PIXEL_CLOCK_KHZ_q(khz_q), .PIXEL_CLOCK_KHZ_wr(wr_unused[1]),
        .H_ACTIVE_q(h_active_q), .H_ACTIVE_wr(wr_unused[2]), .H_FP_q(h_fp_q), .H_FP_wr(wr_unused[3]),
        .H_SYNC_q(h_sync_q), .H_SYNC_wr(wr_unused[4]), .H_BP_q(h_bp_q), .H_BP_wr(wr_unused[5]),
        .V_ACTIVE_q(v_active_q), .V_ACTIVE_wr(wr_unused[6]), .V_FP_q(v_fp_q), .V_FP_wr(wr_unused[7]),
        .V_SYNC_q(v_sync_q), .V_SYNC_wr(wr_unused[8]), .V_BP_q(v_bp_q), .V_BP_wr(wr_unused[9]),
        .H_TOTAL_i(h_total), .V_TOTAL_i(v_total), .FRAME_COUNT_i(frame_count),
        `CAMHEAD_AXIL_CONNECT);

    assign pixel_clock_khz = khz_q;

    // Totals, saturating at 2^32 - 1 like the model.
    wire [33:0] h_sum = {2'b00, h_active_q} + {2'b00, h_fp_q} + {2'b00, h_sync_q} + {2'b00, h_bp_q};
    wire [33:0] v_sum = {2'b00, v_active_q} + {2'b00, v_fp_q} + {2'b00, v_sync_q} + {2'b00, v_bp_q};
    assign h_total = h_sum[33:32] != 2'b00 ? 32'hffffffff : h_sum[31:0];
    assign v_total = v_sum[33:32] != 2'b00 ? 32'hffffffff : v_sum[31:0];
    wire timing_ok = h_active_q != 0 && h_fp_q != 0 && h_sync_q != 0 && h_bp_q != 0 &&
                     v_active_q != 0 && v_fp_q != 0 && v_sync_q != 0 && v_bp_q != 0 &&
                     h_total <= 32'd16384 && v_total <= 32'd16384;

    // Soft reset: every register back to its reset value (1080p60, disabled), the generator
    // and FRAME_COUNT restart, as the model's reset().
    assign soft_reset = ctrl_wr && ctrl_q[CTRL_SOFT_RESET_LSB];

    logic [1:0] locked_sync;
    always @(posedge aclk) locked_sync <= !aresetn ? 2'b00 : {locked_sync[0], pclk_locked};
    wire locked = locked_sync[1] && timing_ok;
    wire run_a = ctrl_q[CTRL_ENABLE_LSB] && locked && !soft_reset;

    // ---- pixel clock domain
    logic [2:0] run_p;            // synchroniser of run_a
    logic [14:0] hc, vc;          // position in the frame
    logic [14:0] ha, hf, hs, vac, vf, vs; // copies taken at each frame start
    logic [14:0] ht, vt;
    logic frame_toggle_p, vblank_toggle_p, in_vblank_p, running;
    always @(posedge pclk) begin
        run_p <= {run_p[1:0], run_a};
        if (!run_p[1]) begin
            running <= 1'b0;
            hc <= 15'd0;
            vc <= 15'd0;
            in_vblank_p <= 1'b1;
        end else if (!running || (hc == ht - 15'd1 && vc == vt - 15'd1)) begin
            // frame start: take the timing now, so a change applies from this frame on
            if (running)
                frame_toggle_p <= !frame_toggle_p;
            running <= 1'b1;
            ha <= h_active_q[14:0];
            hf <= h_fp_q[14:0];
            hs <= h_sync_q[14:0];
            vac <= v_active_q[14:0];
            vf <= v_fp_q[14:0];
            vs <= v_sync_q[14:0];
            ht <= h_total[14:0];
            vt <= v_total[14:0];
            hc <= 15'd0;
            vc <= 15'd0;
            in_vblank_p <= 1'b0;
        end else if (hc == ht - 15'd1) begin
            hc <= 15'd0;
            vc <= vc + 15'd1;
            if (vc + 15'd1 == vac) begin
                in_vblank_p <= 1'b1;
                vblank_toggle_p <= !vblank_toggle_p;
            end
        end else begin
            hc <= hc + 15'd1;
        end
    end
    initial begin
        frame_toggle_p = 1'b0;
        vblank_toggle_p = 1'b0;
        running = 1'b0;
        run_p = 3'b000;
    end
    wire active = running && hc < ha && vc < vac;
    wire hsync_on = running && hc >= ha + hf && hc < ha + hf + hs;
    wire vsync_on = running && vc >= vac + vf && vc < vac + vf + vs;
    // POLARITY: 1 = the output is high while active (the reset 7: all three active high)
    assign de = active ~^ polarity_q[POLARITY_DE_LSB];
    assign hsync = hsync_on ~^ polarity_q[POLARITY_HSYNC_LSB];
    assign vsync = vsync_on ~^ polarity_q[POLARITY_VSYNC_LSB];
    assign x = hc[13:0];
    assign y = vc[13:0];
    assign sof = running && hc == 15'd0 && vc == 15'd0;

    // ---- back to aclk: frame starts, vertical blanking
    logic [2:0] frame_sync_a, vblank_sync_a;
    logic [1:0] in_vblank_a;
    always @(posedge aclk) begin
        if (!aresetn) begin
            frame_sync_a <= 3'b000;
            vblank_sync_a <= 3'b000;
            in_vblank_a <= 2'b11;
            frame_count <= 32'd0;
        end else begin
            frame_sync_a <= {frame_sync_a[1:0], frame_toggle_p};
            vblank_sync_a <= {vblank_sync_a[1:0], vblank_toggle_p};
            in_vblank_a <= {in_vblank_a[0], in_vblank_p};
            if (soft_reset)
                frame_count <= 32'd0;
            else if (frame_sync_a[2] != frame_sync_a[1])
                frame_count <= frame_count + 32'd1;
        end
    end
    assign vblank_start = vblank_sync_a[2] != vblank_sync_a[1];

    always @* begin
        status_i = 32'h0;
        status_i[STATUS_LOCKED_LSB] = locked;
        status_i[STATUS_IN_VBLANK_LSB] = in_vblank_a[1] || !run_a;
    end

    logic unused;
    assign unused = &{1'b0, wr_unused, ctrl_q, h_active_q[31:15], h_fp_q[31:15], h_sync_q[31:15],
                      h_bp_q, v_active_q[31:15], v_fp_q[31:15], v_sync_q[31:15], v_bp_q,
                      vf, vs, run_p[2], h_total[31:15], v_total[31:15], hc[14], vc[14]};
endmodule
