"""The MPEG-4 FBA bitstream (ISO/IEC 14496-2 face and body animation, predictive mode)."""
