// camrx_linebuf: one line of raw pixels for camrx's demosaic, a simple dual-port RAM (one
// write port, one registered read port with enable) in the form Yosys and Vivado infer as
// block RAM. The read data holds while re is low, so camrx can stall its pipeline on it.
module camrx_linebuf #(
    parameter int unsigned DEPTH = 4096,
    parameter int unsigned AW = 12,
    parameter int unsigned DW = 12
) (
    input  logic          clk,
    input  logic          we,
    input  logic [AW-1:0] waddr,
    input  logic [DW-1:0] wdata,
    input  logic          re,
    input  logic [AW-1:0] raddr,
    output logic [DW-1:0] rdata
);
    logic [DW-1:0] mem [DEPTH];

    always @(posedge clk) begin
        if (we) mem[waddr] <= wdata;
        if (re) rdata <= mem[raddr];
    end
endmodule
