"""What every layer may use: input checks and errors, the one table of codes and tolerances, result types,
Warp start-up and device names, zero-copy inputs. Imports nothing else of quadproj.
"""
