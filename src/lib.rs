//! pneu: closed-loop runner (in progress).
