// scanout: reads the shown panorama framebuffer from DDR and streams it, one frame per frame
// start of the timing controller, as AXI4-Stream video for the HDMI path (the
// "AXI4-Stream to Video Out" bridge between it and the transmitter aligns it to the vtc's
// timing and crosses to the pixel clock). Registers: ip/scanout.json (bank generated from
// it); behaviour as the emulated ScanoutModel (hal/emu/src/scanout_model.cpp), which
// tests/rtl checks byte for byte.
//
// DDR side: an AXI4 read master, 64-bit data, INCR bursts of at most 16 beats (the Zynq-7000
// HP ports are AXI3) that never cross a 4 KiB boundary, one burst in flight. Each line is
// FB_ADDR[shown] + y * STRIDE, width * bytes-per-pixel bytes long.
// Stream side: one pixel per beat, its bytes in tdata[8*bpp-1:0] (RGB888: R in [7:0], G, B;
// XRGB8888 the little-endian word; YUYV two bytes; MONO8 one), tuser on the first pixel of a
// frame, tlast on the last of each line; back-pressure by tready.
// A frame whose FB_ADDR/STRIDE/FORMAT cannot supply width x height pixels (address or stride
// not a multiple of 64, stride shorter than a line, unknown format) is not read: its lines
// count in UNDERRUN_COUNT, as in the model. A frame start that comes while the previous frame
// is still being read counts that frame's unread lines there too; the late frame goes on.
`include "camhead_axi_lite.svh"
module scanout (
    input  logic        aclk,
    input  logic        aresetn,
    `CAMHEAD_AXIL_SLAVE_PORTS(16),
    // from the timing controller
    input  logic        frame_start,   // one tick: fetch the next frame
    input  logic        in_vblank,
    input  logic [13:0] width,         // its H_ACTIVE
    input  logic [13:0] height,        // its V_ACTIVE
    // AXI4 read master (DDR)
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
    // AXI4-Stream video out
    output logic [31:0] m_axis_tdata,
    output logic        m_axis_tuser,
    output logic        m_axis_tlast,
    output logic        m_axis_tvalid,
    input  logic        m_axis_tready
);
`include "scanout_defs.svh"

    logic [31:0] ctrl_q, fb_addr0_q, fb_addr1_q, fb_index_q, stride_q, format_q;
    logic ctrl_wr, fb_index_wr, underrun_rd;
    logic [3:0] wr_unused;
    logic [31:0] status_i, underrun_count, line_count, frame_count;
    logic soft_reset;

    panohead_scanout_regs regs (
        .aclk, .aresetn, .sw_reset(soft_reset),
        .CTRL_q(ctrl_q), .CTRL_wr(ctrl_wr), .STATUS_i(status_i),
        .FB_ADDR0_q(fb_addr0_q), .FB_ADDR0_wr(wr_unused[0]),
        .FB_ADDR1_q(fb_addr1_q), .FB_ADDR1_wr(wr_unused[1]),
        .FB_INDEX_q(fb_index_q), .FB_INDEX_wr(fb_index_wr),
        .STRIDE_q(stride_q), .STRIDE_wr(wr_unused[2]),
        .FORMAT_q(format_q), .FORMAT_wr(wr_unused[3]),
        .UNDERRUN_COUNT_i(underrun_count), .UNDERRUN_COUNT_rd(underrun_rd),
        .LINE_COUNT_i(line_count), .FRAME_COUNT_i(frame_count),
        `CAMHEAD_AXIL_CONNECT);

    assign soft_reset = ctrl_wr && ctrl_q[CTRL_SOFT_RESET_LSB];
    wire enabled = ctrl_q[CTRL_ENABLE_LSB];

    // ---- framebuffer flips
    logic shown, flip_pending;
    wire requested = fb_index_q[FB_INDEX_INDEX_LSB];
    always @(posedge aclk) begin
        if (!aresetn || soft_reset) begin
            shown <= 1'b0;
            flip_pending <= 1'b0;
        end else if (frame_start && enabled && flip_pending) begin
            shown <= requested;
            flip_pending <= 1'b0;
        end else if (fb_index_wr) begin
            if (ctrl_q[CTRL_FLIP_ON_VSYNC_LSB]) begin
                flip_pending <= requested != shown;
            end else begin
                shown <= requested;
                flip_pending <= 1'b0;
            end
        end
    end

    // ---- frame set-up
    logic [2:0] bpp;
    always @* begin
        case (format_q[FORMAT_PIXEL_LSB +: 3])
            FORMAT_PIXEL_RGB888:   bpp = 3'd3;
            FORMAT_PIXEL_XRGB8888: bpp = 3'd4;
            FORMAT_PIXEL_YUYV:     bpp = 3'd2;
            FORMAT_PIXEL_MONO8:    bpp = 3'd1;
            default:               bpp = 3'd0;
        endcase
    end
    wire [31:0] base = shown ? fb_addr1_q : fb_addr0_q;
    wire [16:0] line_bytes_now = width * bpp;
    wire usable = bpp != 3'd0 && stride_q >= {15'd0, line_bytes_now} && stride_q[5:0] == 6'd0 &&
                  base[5:0] == 6'd0 && width != 14'd0 && height != 14'd0;

    // ---- fetch: one burst at a time
    logic busy;                    // a frame is being read
    logic [13:0] fetch_line;       // line whose bytes are being requested
    logic [16:0] fetch_left;       // bytes of that line not yet requested
    logic [31:0] fetch_addr;       // next request address
    logic [31:0] line_addr;        // start of the line being requested
    logic burst_open;              // a burst was requested and not all its beats are in
    logic [16:0] line_bytes;       // width * bpp of this frame
    logic [13:0] frame_w, frame_h;
    logic [2:0] frame_bpp;
    logic [31:0] frame_stride;
    logic fetch_done;              // every line requested
    logic draining;                // soft reset during a burst: take its beats, drop them

    // beats to request now: the line's rest, at most 16, not across 4 KiB
    wire [13:0] to_4k_beats = 14'd512 - {5'd0, fetch_addr[11:3]};
    wire [16:0] left_beats = (fetch_left + 17'd7) >> 3;
    wire [4:0] burst_beats = (left_beats < 17'd16 && left_beats[13:0] < to_4k_beats) ? left_beats[4:0] :
                             (to_4k_beats < 14'd16 ? to_4k_beats[4:0] : 5'd16);

    assign m_axi_arsize = 3'd3;   // 8 bytes a beat
    assign m_axi_arburst = 2'b01; // INCR

    // ---- unpack: bytes of the current burst into pixels
    logic [127:0] bytes_q;         // up to 16 bytes waiting, byte 0 in [7:0]
    logic [4:0] byte_count;
    logic [16:0] take_left;        // bytes of the line still expected from DDR
    logic [13:0] take_line;        // line the incoming bytes belong to
    wire [3:0] beat_take = take_left >= 17'd8 ? 4'd8 : take_left[3:0];
    assign m_axi_rready = draining || (busy && byte_count <= 5'd8);
    wire beat_in = m_axi_rvalid && m_axi_rready;

    logic [13:0] out_x, out_y;
    wire out_take = m_axis_tvalid && m_axis_tready;
    wire can_emit = busy && byte_count >= {2'b00, frame_bpp} && (!m_axis_tvalid || m_axis_tready);
    logic final_beat;              // the frame's last pixel is on the stream
    wire frame_over = out_take && final_beat;

    always @(posedge aclk) begin
        if (!aresetn) begin
            busy <= 1'b0;
            m_axi_arvalid <= 1'b0;
            burst_open <= 1'b0;
            draining <= 1'b0;
            m_axis_tvalid <= 1'b0;
            final_beat <= 1'b0;
            byte_count <= 5'd0;
            frame_count <= 32'd0;
            line_count <= 32'd0;
            underrun_count <= 32'd0;
        end else begin
            // UNDERRUN_COUNT is read-clear; a count in the same tick is kept
            if (underrun_rd) underrun_count <= 32'd0;
            if (soft_reset) begin
                busy <= 1'b0;
                draining <= burst_open || m_axi_arvalid;
                m_axis_tvalid <= 1'b0;
                byte_count <= 5'd0;
                frame_count <= 32'd0;
                line_count <= 32'd0;
                underrun_count <= 32'd0;
            end else if (frame_start && enabled) begin
                if (busy) begin
                    underrun_count <= (underrun_rd ? 32'd0 : underrun_count) + {18'd0, frame_h - out_y};
                end else begin
                    frame_count <= frame_count + 32'd1;
                    line_count <= 32'd0;
                    if (!usable) begin
                        underrun_count <= (underrun_rd ? 32'd0 : underrun_count) + {18'd0, height};
                    end else begin
                        busy <= 1'b1;
                        frame_w <= width;
                        frame_h <= height;
                        frame_bpp <= bpp;
                        frame_stride <= stride_q;
                        line_bytes <= line_bytes_now;
                        fetch_line <= 14'd0;
                        fetch_left <= line_bytes_now;
                        fetch_addr <= base;
                        line_addr <= base;
                        fetch_done <= 1'b0;
                        take_left <= line_bytes_now;
                        take_line <= 14'd0;
                        out_x <= 14'd0;
                        out_y <= 14'd0;
                        byte_count <= 5'd0;
                        final_beat <= 1'b0;
                    end
                end
            end

            // request
            if (busy && !soft_reset && !m_axi_arvalid && !burst_open && !fetch_done) begin
                m_axi_araddr <= fetch_addr;
                m_axi_arlen <= {3'd0, burst_beats} - 8'd1;
                m_axi_arvalid <= 1'b1;
            end
            if (m_axi_arvalid && m_axi_arready) begin
                m_axi_arvalid <= 1'b0;
                burst_open <= 1'b1;
                if (!draining) begin
                    if (fetch_left <= {9'd0, burst_beats, 3'd0}) begin
                        // line requested completely: next line
                        if (fetch_line == frame_h - 14'd1) begin
                            fetch_done <= 1'b1;
                        end else begin
                            fetch_line <= fetch_line + 14'd1;
                            fetch_left <= line_bytes;
                            fetch_addr <= line_addr + frame_stride;
                            line_addr <= line_addr + frame_stride;
                        end
                    end else begin
                        fetch_left <= fetch_left - {9'd0, burst_beats, 3'd0};
                        fetch_addr <= fetch_addr + {24'd0, burst_beats, 3'd0};
                    end
                end
            end

            // data in, pixels out (one beat in and one pixel out may happen in the same tick)
            if (beat_in && m_axi_rlast) begin
                burst_open <= 1'b0;
                if (draining) draining <= 1'b0;
            end
            if (!soft_reset && busy) begin
                logic [127:0] next_bytes;
                logic [4:0] next_count;
                next_bytes = bytes_q;
                next_count = byte_count;
                if (can_emit) begin
                    m_axis_tdata <= {(frame_bpp >= 3'd4) ? next_bytes[31:24] : 8'd0,
                                     (frame_bpp >= 3'd3) ? next_bytes[23:16] : 8'd0,
                                     (frame_bpp >= 3'd2) ? next_bytes[15:8] : 8'd0,
                                     next_bytes[7:0]};
                    m_axis_tvalid <= 1'b1;
                    m_axis_tuser <= out_x == 14'd0 && out_y == 14'd0;
                    m_axis_tlast <= out_x == frame_w - 14'd1;
                    next_bytes = next_bytes >> (8 * frame_bpp);
                    next_count = next_count - {2'b00, frame_bpp};
                    if (out_x == frame_w - 14'd1) begin
                        out_x <= 14'd0;
                        out_y <= out_y + 14'd1;
                        line_count <= {18'd0, out_y};
                        final_beat <= out_y == frame_h - 14'd1;
                    end else begin
                        out_x <= out_x + 14'd1;
                    end
                end else if (out_take) begin
                    m_axis_tvalid <= 1'b0;
                end
                if (beat_in && !draining) begin
                    next_bytes = next_bytes | ({64'd0, m_axi_rdata & ~(64'hffffffffffffffff << (8 * beat_take))} << (8 * next_count));
                    next_count = next_count + {1'b0, beat_take};
                    if (take_left <= 17'd8) begin
                        take_left <= line_bytes;
                        take_line <= take_line + 14'd1;
                    end else begin
                        take_left <= take_left - 17'd8;
                    end
                end
                bytes_q <= next_bytes;
                byte_count <= next_count;
                if (frame_over) begin
                    busy <= 1'b0;
                    final_beat <= 1'b0;
                end
            end else if (out_take) begin
                m_axis_tvalid <= 1'b0;
            end
        end
    end

    always @* begin
        status_i = 32'h0;
        status_i[STATUS_ACTIVE_LSB] = enabled;
        status_i[STATUS_IN_VBLANK_LSB] = in_vblank;
        status_i[STATUS_SHOWN_LSB] = shown;
        status_i[STATUS_FLIP_PENDING_LSB] = flip_pending;
    end

    logic unused;
    assign unused = &{1'b0, wr_unused, fb_index_q[31:1], format_q[31:3], m_axi_rresp, take_line, fetch_addr[2:0],
                      to_4k_beats[13:5], left_beats[16:5]};
endmodule
