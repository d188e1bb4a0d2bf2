# The recorder is a script around the pinned lcm-logger (logger/mocart-record); see logger/README.md.
