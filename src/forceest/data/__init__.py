"""Recordings: the canonical schema, readers (Parquet, CSV, rosbag), preprocessing."""
