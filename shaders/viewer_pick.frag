#version 450
// Chart-id attachment (R32_UINT) read back under the cursor to pick a chart.
layout(location = 0) flat in uint v_chart;
layout(location = 0) out uint o_chart;

void main() { o_chart = v_chart; }
