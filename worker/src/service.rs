//! The worker loop over iceoryx2. PLACEHOLDER: filled in by the runtime work.
