# How far a consumer of the probe blocks has got: the producer's back-pressure (docs/design.md).
#
# A required consumer (the analysis node, the recorder) publishes this on `probe_progress` after
# it has taken blocks; the simulator (or a player) never publishes a block more than its window
# ahead of the slowest required consumer, so no queue on the way can overflow.

builtin_interfaces/Time stamp   # wall time of the report
string consumer                 # the consumer's name, e.g. "analysis", "recorder"
uint64 next_sequence            # 1, ProbeBlock.sequence after the last block taken (0: none taken yet)
uint64 blocks_taken             # 1, probe blocks taken since the consumer started
