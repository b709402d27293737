// sysid: identity and capability registers, scratch, interrupt aggregation, global soft
// reset and the frame-sync generator of panohead. Registers: ip/sysid.json (the bank
// panohead_sysid_regs is generated from it); behaviour as the emulated head
// (firmware/platform/src/emu_head.cpp scheduleFrame/deliverFrame), which tests/rtl checks.
//
// Frame sync: with FSYNC_CTRL.ENABLE and SOURCE = INTERNAL, a trigger every FSYNC_PERIOD
// clock ticks, the first one FSYNC_PERIOD ticks after ENABLE goes to 1 (FSYNC_PERIOD = 0
// issues none); SOURCE = EXTERNAL triggers on a rising edge of fsync_ext (two-flop
// synchroniser); SOURCE = SOFTWARE on a write of FSYNC_CTRL with TRIGGER = 1 (which also
// works while ENABLE is 0, as a single shot). Each trigger counts in FSYNC_COUNT, latches
// IRQ_STATUS.FRAME_SYNC, pulses frame_start for one tick and drives fsync_out active for
// FSYNC_PULSE ticks (at least one) at FSYNC_CTRL.POLARITY.
// CTRL.SOFT_RESET pulses soft_reset (to every other core) and restarts the generator and
// FSYNC_COUNT; the sysid registers themselves keep their values, so the write that asked
// for the reset still gets its response.
`include "camhead_axi_lite.svh"
module sysid #(
    parameter logic [31:0] BUILD_TIMESTAMP = 32'h0  // set by the synthesis script
) (
    input  logic        aclk,
    input  logic        aresetn,
    // AXI4-Lite slave: the 64 KiB register window
    `CAMHEAD_AXIL_SLAVE_PORTS(16),
    // interrupt sources of the other cores, one-tick pulses, in IRQ_STATUS bit order 1..6
    input  logic        camrx_err,
    input  logic        stitch_done,
    input  logic        stitch_err,
    input  logic        scanout_vblank,
    input  logic        scanout_underrun,
    input  logic        sysmon_alarm,
    output logic        irq,          // the aggregated PL interrupt (level)
    output logic        soft_reset,   // one tick on CTRL.SOFT_RESET = 1
    input  logic        fsync_ext,    // external trigger input (asynchronous)
    output logic        fsync_out,    // to every sensor's trigger pin
    output logic        frame_start   // one tick per trigger, for the receivers
);
`include "sysid_defs.svh"

    logic [31:0] scratch_q, ctrl_q, irq_status_q, irq_mask_q, fsync_ctrl_q, fsync_period_q, fsync_pulse_q;
    logic ctrl_wr, fsync_ctrl_wr;
    logic scratch_wr_unused, irq_status_wr_unused, irq_mask_wr_unused, fsync_period_wr_unused, fsync_pulse_wr_unused;
    logic [31:0] irq_set;
    logic [31:0] fsync_count;

    panohead_sysid_regs regs (
        .aclk, .aresetn, .sw_reset(1'b0),
        .MAGIC_i(MAGIC_RESET), .DESIGN_ID_i(DESIGN_ID_VALUE), .VERSION_i(DESIGN_VERSION_VALUE),
        .BUILD_TIMESTAMP_i(BUILD_TIMESTAMP), .CAPS_i(CAPS_RESET),
        .SCRATCH_q(scratch_q), .SCRATCH_wr(scratch_wr_unused),
        .CTRL_q(ctrl_q), .CTRL_wr(ctrl_wr),
        .IRQ_STATUS_set(irq_set), .IRQ_STATUS_q(irq_status_q), .IRQ_STATUS_wr(irq_status_wr_unused),
        .IRQ_MASK_q(irq_mask_q), .IRQ_MASK_wr(irq_mask_wr_unused),
        .FSYNC_CTRL_q(fsync_ctrl_q), .FSYNC_CTRL_wr(fsync_ctrl_wr),
        .FSYNC_PERIOD_q(fsync_period_q), .FSYNC_PERIOD_wr(fsync_period_wr_unused),
        .FSYNC_PULSE_q(fsync_pulse_q), .FSYNC_PULSE_wr(fsync_pulse_wr_unused),
        .FSYNC_COUNT_i(fsync_count),
        `CAMHEAD_AXIL_CONNECT);

    wire enable = fsync_ctrl_q[FSYNC_CTRL_ENABLE_LSB];
    wire [1:0] source = fsync_ctrl_q[FSYNC_CTRL_SOURCE_LSB +: 2];
    wire polarity_low = fsync_ctrl_q[FSYNC_CTRL_POLARITY_LSB];

    // SOFT_RESET and TRIGGER are wo bits: they act in the tick after the write (the bank's
    // strobe), and read back as 0.
    assign soft_reset = ctrl_wr && ctrl_q[CTRL_SOFT_RESET_LSB];
    wire sw_trigger = fsync_ctrl_wr && fsync_ctrl_q[FSYNC_CTRL_TRIGGER_LSB] &&
                      source == FSYNC_CTRL_SOURCE_SOFTWARE;

    // External trigger: two-flop synchroniser and rising-edge detect.
    logic [2:0] ext_sync;
    always @(posedge aclk) begin
        if (!aresetn) ext_sync <= 3'b000;
        else ext_sync <= {ext_sync[1:0], fsync_ext};
    end
    wire ext_edge = ext_sync[1] && !ext_sync[2];

    // Internal source: counts ticks since ENABLE (or since the last trigger).
    logic [31:0] ticks;
    logic enable_q;
    wire internal_fire = enable && source == FSYNC_CTRL_SOURCE_INTERNAL && fsync_period_q != 0 &&
                         ticks == fsync_period_q - 32'd1;
    wire trigger = internal_fire ||
                   (enable && source == FSYNC_CTRL_SOURCE_EXTERNAL && ext_edge) ||
                   sw_trigger;
    logic [31:0] pulse_left;

    always @(posedge aclk) begin
        if (!aresetn || soft_reset) begin
            ticks <= 32'd0;
            enable_q <= 1'b0;
            fsync_count <= 32'd0;
            pulse_left <= 32'd0;
            frame_start <= 1'b0;
        end else begin
            enable_q <= enable;
            if (!enable || (enable && !enable_q) || internal_fire) ticks <= 32'd0;
            else ticks <= ticks + 32'd1;
            frame_start <= trigger;
            if (trigger) begin
                fsync_count <= fsync_count + 32'd1;
                pulse_left <= (fsync_pulse_q == 32'd0) ? 32'd1 : fsync_pulse_q;
            end else if (pulse_left != 32'd0) begin
                pulse_left <= pulse_left - 32'd1;
            end
        end
    end
    assign fsync_out = (pulse_left != 32'd0) ^ polarity_low;

    // Interrupt aggregation: sources latch into IRQ_STATUS (w1c in the bank).
    always @* begin
        irq_set = 32'h0;
        irq_set[IRQ_STATUS_FRAME_SYNC_LSB] = trigger;
        irq_set[IRQ_STATUS_CAMRX_ERR_LSB] = camrx_err;
        irq_set[IRQ_STATUS_STITCH_DONE_LSB] = stitch_done;
        irq_set[IRQ_STATUS_STITCH_ERR_LSB] = stitch_err;
        irq_set[IRQ_STATUS_SCANOUT_VBLANK_LSB] = scanout_vblank;
        irq_set[IRQ_STATUS_SCANOUT_UNDERRUN_LSB] = scanout_underrun;
        irq_set[IRQ_STATUS_SYSMON_ALARM_LSB] = sysmon_alarm;
    end
    assign irq = ctrl_q[CTRL_IRQ_ENABLE_LSB] && ((irq_status_q & irq_mask_q) != 32'h0);

    logic unused;
    assign unused = &{1'b0, scratch_q, scratch_wr_unused, irq_status_wr_unused, irq_mask_wr_unused,
                      fsync_period_wr_unused, fsync_pulse_wr_unused};
endmodule
