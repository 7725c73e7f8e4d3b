"""Notes -> segments: the objective f1-f4, the production prefix DP, the paper's
reference DP, the online segmenter with a look-ahead, and the JSON report."""
