/* SPDX-License-Identifier: BSD-2-Clause */
/* libpa10: symbol export macro. Every public function is marked PA10_API. */
#ifndef PA10_EXPORT_H
#define PA10_EXPORT_H

#if defined(PA10_STATIC_BUILD)
#define PA10_API
#elif defined(__GNUC__) || defined(__clang__)
#define PA10_API __attribute__((visibility("default")))
#else
#define PA10_API
#endif

#endif
