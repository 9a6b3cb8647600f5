"""The command-line tools (prt-cook, prt-probe, prt-contact-sheet, prt-sh-demo): argument
parsing and output only; what they compute lives in the library modules."""
