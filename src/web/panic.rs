//! A panic, once (§3, the interactive system): the hook records the first panic's message, logs
//! it with its stack, and tells the page at once through the listener it registered. A call that
//! panicked traps with the handle's borrow still taken and its state half-changed, so the page
//! stops calling the handle from then on; the autosaved work, kept outside the wasm, is safe.

use std::cell::RefCell;
use wasm_bindgen::prelude::*;

thread_local! {
    static FIRST: RefCell<Option<String>> = const { RefCell::new(None) };
    static LISTENER: RefCell<Option<js_sys::Function>> = const { RefCell::new(None) };
}

/// Replaces the default hook (which only prints) with one that records and tells.
pub(super) fn install() {
    std::panic::set_hook(Box::new(|info| {
        console_error_panic_hook::hook(info);
        let message = info.to_string();
        let first = FIRST.with(|f| match f.try_borrow_mut() {
            Ok(mut f) if f.is_none() => {
                *f = Some(message.clone());
                true
            }
            _ => false,
        });
        if first {
            LISTENER.with(|l| {
                if let Ok(l) = l.try_borrow() {
                    if let Some(listener) = l.as_ref() {
                        // The listener must not call back into the wasm: the trap is still to come.
                        let _ = listener.call1(&JsValue::NULL, &JsValue::from_str(&message));
                    }
                }
            });
        }
    }));
}

/// The first panic's message, if this instance has panicked.
#[wasm_bindgen]
pub fn panicked() -> Option<String> {
    FIRST.with(|f| f.try_borrow().ok().and_then(|f| f.clone()))
}

/// Registers the function told (once, with the message) when this instance panics.
#[wasm_bindgen]
pub fn on_panic(listener: js_sys::Function) {
    LISTENER.with(|l| {
        if let Ok(mut l) = l.try_borrow_mut() {
            *l = Some(listener);
        }
    });
}
